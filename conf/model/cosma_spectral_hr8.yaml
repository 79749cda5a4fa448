# Fig. 8.11 (§8.2.4), ablation of the spectral CoSMA: hr_p = 8 per patch (full model: 10);
# everything else as conf/model/cosma_spectral.yaml (thesis optimizer settings included).
defaults:
  - cosma_spectral
  - _self_
name: cosma_spectral_hr8
latent_dim: 8
