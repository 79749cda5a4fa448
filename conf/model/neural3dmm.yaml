# Neural3DMM [BBP+19] (§4.2, §8.1): spiral convolutions on the sampling hierarchy of CoMA
# (factors 4), encoder 16-32-64-128, decoder 64-32-32-16 -> 3, spirals oriented by a reference
# vertex: 2 rings dilated by 2 on the two finest levels, 1 ring on the others, padded / cut to
# int(mean + 2 std) of each level's spiral lengths (the authors' DFAUST setting); one model per
# connectivity; whole-mesh standardization (§8.1). hr = 1024 as Table 8.1 (GALLOP, FAUST).
defaults:
  - neural3dmm_schema
  - _self_
name: neural3dmm
arch: neural3dmm
latent_dim: 1024
encoder_channels: [16, 32, 64, 128]
decoder_channels: [128, 64, 32, 32, 16]
downsampling_factors: [4, 4, 4, 4]
spiral_rings: [2, 2, 1, 1]
dilation: [2, 2, 1, 1]
spiral_lengths: null  # null: the authors' int(mean + 2 std) per level; or one fixed length per level
reference_vertex: 0
loss: l1  # the authors' training loss (mean absolute coordinate error); mse: eq. (2.3). For CoMA
# on the horse L1 lowered the test RecErr from 7.57 to 6.16 (conf/model/coma.yaml); for Neural3DMM it raised
# it from 6.92 to 7.19 (300 epochs, seed 0; table_8_2_baselines_horse_reduced), kept for the authors' setting.
train:  # the authors' settings (Neural3DMM code, DFAUST); the thesis gives none for its baselines.
  # Authors: Adam lr 1e-3 decayed by 0.99 per epoch (not used here; train.lr_decay=0.99
  # train.lr_decay_every=1 sets it), weight decay 5e-5, batch 16, 300 epochs, L1 loss. With the
  # MSE loss a constant 1e-3 converges: GALLOP horse test RecErr 12.5 after 60 epochs
  # (weight decay 0), 6.92 after 300 (seed 0; thesis 4.7 ± 0.1; mean shape 108.7).
  # With the L1 loss (table_8_2_baselines_horse_reduced, 300 epochs, seed 0): 7.19 constant, 5.33 with
  # the authors' decay (neural3dmm_lr_decay), 3.43 with the decay at batch 4 (neural3dmm_batch4_lr_decay).
  lr: 1.0e-3
  weight_decay: 5.0e-5
  batch_size: 16
  epochs: 300
