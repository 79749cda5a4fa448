# SYN (§7.1.4): bent triangles, 625 shapes x 153 vertices, 569 train / 56 test.
defaults:
  - dataset_schema
  - _self_
name: syn
loader: syn
params:
  n_grid: 25
  seed: 0
  noise_std: 0.15
  test_fraction: 0.09
latent_dim: 10  # hr = 10 as for CoMA and the CoSMAs in Table 8.5
normalization:
  mode: sequence
  method: centered
semiregular: native  # SR collection (prepare_sr): SYN is one level-4 patch already
