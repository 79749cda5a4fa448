# @package _global_
# Table 8.4 (§8.2.1) on BEAMS, the generated stand-in for TRUCK; component-wise errors averaged.
defaults:
  - beams
  - _self_
table:
  name: table_8_4
  title: "Table 8.4 on BEAMS (thesis: TRUCK)"
  include_thesis_models: true
  models: [pca, fc_ae, patch_pca, coma, neural3dmm, subdivnet, meshconv, cclb_ae_beams]  # baselines: one model per component (the thesis has none on TRUCK)
