# Fig. 8.11 (§8.2.4), ablation of the spatial CoSMA: without the surface-aware loss: the plain patch MSE (eq. 5.8);
# everything else as conf/model/cosma_spatial.yaml (thesis optimizer settings included).
defaults:
  - cosma_spatial
  - _self_
name: cosma_spatial_no_sa
surface_aware: false
