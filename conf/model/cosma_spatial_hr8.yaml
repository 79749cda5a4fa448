# Fig. 8.11 (§8.2.4), ablation of the spatial CoSMA: hr_p = 8 per patch (full model: 10);
# everything else as conf/model/cosma_spatial.yaml (thesis optimizer settings included).
defaults:
  - cosma_spatial
  - _self_
name: cosma_spatial_hr8
latent_dim: 8
