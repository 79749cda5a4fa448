# FAUST registrations (§7.1.2); not redistributable: download them yourself into data/raw/faust.
defaults:
  - dataset_schema
  - _self_
name: faust
params:
  protocol: unknown_individuals
loader: faust
latent_dim: 16
normalization:
  mode: sequence
  method: centered
real_data: true  # read from files (shared data folder or data/raw), not generated
