# Control of Table 8.8's unsupervised CCLB-AE, one half of the true-map control
# (cclb_ae_unsupervised_true_maps): the encoder pools with the true maps (the frame's latent basis
# from the identity correspondence, eq. 5.15) while the losses keep the estimated targets Pi V.
# With cclb_ae_unsupervised_true_targets it says which part the estimated maps' cost comes from.
defaults:
  - cclb_ae_unsupervised
  - _self_
name: cclb_ae_unsupervised_true_pooling
oracle_maps: [pooling]
