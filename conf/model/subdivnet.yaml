# SubdivNet autoencoder (§8.5, Table 8.11): the CoSMA layout with SubdivNet's face convolutions
# [HLG+22] (kernel size 3, stride 1, dilation 1, ReLU) on the whole SR mesh of each connectivity
# (input: the 9 vertex coordinates of every face), encoder 16-6 with a 4-to-1 face pooling after
# each convolution, FC to hr, decoder FC -> unpool -> 32 -> unpool -> 16 -> 9, averaged onto the
# vertices; one model per connectivity; whole-mesh standardization (§8.1). hr = 1024 as Table 8.1
# (19,675,855 parameters for 100 base faces at rl = 4; 5,455 + 196,704 nb for nb base faces).
defaults:
  - subdivnet_schema
  - _self_
name: subdivnet
arch: subdivnet
latent_dim: 1024
encoder_channels: [16, 6]
decoder_channels: [32, 16]
train:  # the thesis gives no optimizer settings for its baselines; Adam at 1e-3 and batch 4 as
  # conf/model/coma.yaml (9 Adam steps per epoch on GALLOP's 34 training frames per animal), 300 epochs.
  # GALLOP horse, seed 0: 11.6 at batch 4, 18.4 at batch 16 (subdivnet_batch16;
  # table_8_2_baselines_horse_reduced; thesis 7.0 ± 1.8), both still underfit.
  lr: 1.0e-3
  weight_decay: 0.0
  batch_size: 4
  epochs: 300
