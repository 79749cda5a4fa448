# GALLOP irregular (§7.1.1): horse, camel, elephant, 48 frames each, first 70% train.
# Real meshes from the shared data folder (MESHAE_SHARED_DATA) or data/raw/gallop.
# Normalized with the global min/max of each animal's sequence, as the shared files' norm_min/max.
defaults:
  - dataset_schema
  - _self_
name: gallop
loader: gallop
params:
  animals: [horse, camel, elephant]
latent_dim: 16  # PCA with 16 components per animal (DESIGN.md); 34 training frames bound hr
normalization:
  mode: sequence
  method: minmax
report_by: sequence  # Table 8.2 has one column per animal
real_data: true  # read from files (shared data folder or data/raw), not generated
semiregular: remesh  # SR collection (prepare_sr): each sequence's template remeshed by Table 7.1's remesh jobs
