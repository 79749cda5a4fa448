# Control of Table 8.8's unsupervised CCLB-AE: its training exactly (L = L1 + 10 L2, dropout 0.5,
# the same schedule and optimizer) with the true maps (the identity within the sequence) in place
# of the estimated ones. What it gains over cclb_ae_unsupervised is what the estimated maps cost.
defaults:
  - cclb_ae_unsupervised
  - _self_
name: cclb_ae_unsupervised_true_maps
maps: supervised
