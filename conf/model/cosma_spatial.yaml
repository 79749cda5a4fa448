# Spatial CoSMA (§5.2, Table 5.1): one joint model for the padded (PS = 2) level-4 patches of all
# SR meshes of a collection; hexagonal convolutions KS 2/1/1/2/1 with 16/32 channels, ReLU,
# hr_p = 10 per patch -> 30,090 parameters; surface-aware loss (eq. 5.9), patch rotations
# 0/120/240 degrees as augmentation (§8.1).
# Thesis optimizer (§8.1): Adam, 150 epochs; model.train overrides the experiment's train.* with them.
defaults:
  - cosma_spatial_schema
  - _self_
name: cosma_spatial
arch: cosma_spatial
latent_dim: 10
level: 4
padding: 2
channels: [16, 32]
kernel_sizes: [2, 1, 1, 2, 1]
surface_aware: true
rotation_augment: true
hex_backend: axial  # one conv2d per layer; hexagdly / gather give the same outputs
patches_per_batch: 100  # a batch = frames holding ~100 patches, as the authors' 100-patch batches
train:  # the thesis's optimizer settings for this model (§8.1), whatever the experiment says
  lr: 1.0e-3
  epochs: 150
