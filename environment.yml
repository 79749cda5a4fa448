# Conda environment for meshae (CPU). GPU users: replace the torch line by the CUDA build
# matching their driver. Versions as in requirements.txt (tested together on Python 3.11).
name: meshae
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - torch==2.13.0
      - -r requirements.txt
      - -e .
# hexagdly (spatial CoSMA) must be installed without its dependencies, after the environment:
#   pip install --no-deps hexagdly==2.0.2
