# Small fully connected autoencoder (§3.3), trained by the shared loop, one per connectivity.
defaults:
  - fc_ae_schema
  - _self_
name: fc_ae
arch: fc_ae
hidden: [128]
activation: elu
dropout: 0.0
