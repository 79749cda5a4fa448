# A 36-shape SYN (6 x 6 grid of alpha, beta) for the smoke test and CI.
defaults:
  - syn
  - _self_
name: syn_tiny
params:
  n_grid: 6
  test_fraction: 0.25
latent_dim: 4
