# Control of Table 8.8's unsupervised CCLB-AE, the other half of the true-map control
# (cclb_ae_unsupervised_true_maps): the losses L1 and L2 compare with the true mesh while the
# encoder pools through the estimated maps (the frame's latent basis C_{t->i} Y_t from the
# estimated functional map). See cclb_ae_unsupervised_true_pooling.
defaults:
  - cclb_ae_unsupervised
  - _self_
name: cclb_ae_unsupervised_true_targets
oracle_maps: [targets]
