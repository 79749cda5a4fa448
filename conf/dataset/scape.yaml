# SCAPE, 71 poses of one individual (§7.1.2); provide the meshes in data/raw/scape.
defaults:
  - dataset_schema
  - _self_
name: scape
loader: scape
params: {}
latent_dim: 16
normalization:
  mode: sequence
  method: centered
real_data: true  # read from files (shared data folder or data/raw), not generated
