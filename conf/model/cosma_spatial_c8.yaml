# Fig. 8.11 (§8.2.4), ablation of the spatial CoSMA: 2^3 and 2^4 channels (full model: 2^4 and 2^5);
# everything else as conf/model/cosma_spatial.yaml (thesis optimizer settings included).
defaults:
  - cosma_spatial
  - _self_
name: cosma_spatial_c8
channels: [8, 16]
