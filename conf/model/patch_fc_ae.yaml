# Patch FC-AE (joint, gradient-trained): one shared MLP autoencoder for the zero-mean level-4
# patches of all SR meshes of a collection (CoSMA's patch sharing, §5.2, without its
# convolutions); hr_p = 10 per patch as CoSMA (Table 5.1).
defaults:
  - patch_fc_ae_schema
  - _self_
name: patch_fc_ae
arch: patch_fc_ae
latent_dim: 10
level: 4
hidden: [64]
activation: elu
