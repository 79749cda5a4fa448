# MeshConv [ZWL+20] (§4.2, §8.1): spatially varying convolutions (kernels from a shared basis of
# M = 17, per-vertex coefficients), strided vertex sampling (stride 2, receptive fields of radius 2,
# two steps: horse 8,431 -> 2,274 -> 442 vertices), residual paths of rate 0.9, no FC layer; the
# code is 9 channels on each latent vertex (Table 8.1: 9 · 454 horse, 9 · 1,122 camel).
# One model per connectivity; whole-mesh standardization (§8.1).
defaults:
  - meshconv_schema
  - _self_
name: meshconv
arch: meshconv
latent_dim: 9  # per latent vertex; hr = 9 · n_L
encoder_channels: [32, 64, 128]
decoder_channels: [128, 64, 32]
levels: 2
stride: 2
radius_pool: 2
radius_unpool: 2
basis_size: 17
residual_rate: 0.9
latent_vertices: [0]
# The thesis could not train MeshConv on the elephant (42,321 vertices, > 20 M parameters, out of
# a 40 GB GPU; Table 8.2 "–"). Ours would have ~50 M parameters there and ~5x the horse's step time.
max_vertices: 30000
train:  # the thesis gives no optimizer settings for its baselines; 300 epochs as the other baselines, batch 16
  # (the others' batch 4 was measured for them, not for MeshConv, ~24 s per horse epoch on one core).
  # Authors' released configuration: Adam lr 1e-4, L1 + Laplacian loss, ~10^5 steps; GALLOP gives
  # 34 training frames per animal (3 steps of 16 per epoch), so 300 epochs are 900 steps.
  lr: 1.0e-3
  weight_decay: 0.0
  batch_size: 16
  epochs: 300
