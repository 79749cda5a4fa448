# The Table 8.2 CCLB-AE with torch's default Adam (beta2 = 0.999) instead of the authors' 0.99:
# the optimizer our CCLB-AE runs used before 2026-12-22, for the comparison of
# cclb_schedule_reduced.
defaults:
  - cclb_ae
  - _self_
name: cclb_ae_torch_adam
train:
  betas: [0.9, 0.999]
