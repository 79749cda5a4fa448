# Fig. 8.11 (§8.2.4), ablation of the spectral CoSMA: 2^3 and 2^4 channels (full model: 2^4 and 2^5);
# everything else as conf/model/cosma_spectral.yaml (thesis optimizer settings included).
defaults:
  - cosma_spectral
  - _self_
name: cosma_spectral_c8
channels: [8, 16]
