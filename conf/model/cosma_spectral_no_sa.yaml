# Fig. 8.11 (§8.2.4), ablation of the spectral CoSMA: without the surface-aware loss: the plain patch MSE (eq. 5.8);
# everything else as conf/model/cosma_spectral.yaml (thesis optimizer settings included).
defaults:
  - cosma_spectral
  - _self_
name: cosma_spectral_no_sa
surface_aware: false
