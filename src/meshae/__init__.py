"""meshae: low-dimensional representations for diverse collections of 3D surface meshes.

Layers (each imports only from the layers below it), see ``../shared/DESIGN.md``:
``utils`` / ``geometry`` / ``datasets`` at the bottom, ``remesh`` / ``patches`` /
``correspondence`` above them, ``nn`` and ``models`` above those, ``studies``, then ``run``
(Hydra, MLflow, paths) and the Snakemake workflow on top.
"""

__version__ = "0.1.0"
