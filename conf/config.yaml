# Primary config of meshae's entry points (meshae-prepare / -train / -evaluate / -table).
# One run = one (dataset, model, seed); an experiment file (experiment=table_8_5) selects a
# thesis table and what it overrides. Every key is typed by meshae.run.schema: a wrong key or
# type fails at composition naming its path. Override anything on the command line, e.g.
#   meshae-train dataset=beams model=fc_ae train.epochs=3 train.seed=1
defaults:
  - meshae_schema
  - dataset: syn
  - model: pca
  - train: default
  - tracking: sqlite
  - _self_
  - optional experiment: null
  - override hydra/job_logging: stdout  # no <job>.log file in the working directory

hydra:
  run:
    dir: .  # write nothing of Hydra's own: outputs go to paths.* under results/
  output_subdir: null
  job:
    chdir: false
