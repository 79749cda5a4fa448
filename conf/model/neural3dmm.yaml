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
train:  # the authors' settings (Neural3DMM code, DFAUST) but the batch; the thesis gives none for its baselines.
  # Authors: Adam lr 1e-3 decayed by 0.99 per epoch (1e-3 -> 4.9e-5 by epoch 300), weight decay 5e-5,
  # batch 16, 300 epochs, L1 loss. Batch 4 here, as conf/model/coma.yaml: 34 training frames per
  # GALLOP animal give 3 Adam steps per epoch at 16, 9 at 4. GALLOP horse, 300 epochs, L1 loss
  # (table_8_2_baselines_horse_reduced, seed 0): 7.19 at batch 16 with a constant rate
  # (neural3dmm_batch16_constant_lr), 6.99 at batch 4 constant (neural3dmm_constant_lr), 5.33 at batch
  # 16 with the decay (neural3dmm_batch16), 3.43 with both (this default); seeds 0-2 3.45 ± 0.15 against
  # 7.92 ± 0.61 for batch 16 constant (table_8_2_baselines_horse_seeds_reduced; thesis 4.7 ± 0.1).
  # With MSE and batch 16 constant: 12.5 after 60 epochs (weight decay 0), 6.92 after 300.
  lr: 1.0e-3
  weight_decay: 5.0e-5
  batch_size: 4
  lr_decay: 0.99
  lr_decay_every: 1
  epochs: 300
