# @package _global_
# REDUCED setting of Table 8.4 for the CoSMAs on BEAMS, the generated TRUCK stand-in (not the
# thesis setting): 15 of 150 epochs, one seed; one joint model for all six components (the thesis
# trains its CoSMAs on all TRUCK parts at once, §8.2.1), level-4 patches of their 15-20-face bases.
# 15 epochs here present 1.02M patches (3,780 training frames x 18 patches per epoch), as many as
# 150 epochs of Table 8.6 on GALLOP (68 frames x 215 patches); 142 s per spatial epoch on 2 cores.
# The thesis setting is table_8_4; table_8_7_cosma_reduced tests these runs on GALLOP.
defaults:
  - beams
  - _self_
model:
  train:
    epochs: 15
table:
  name: table_8_4_cosma_reduced
  thesis_table: "8.4"
  title: "Table 8.4 on BEAMS, CoSMAs in a REDUCED setting (15 epochs, 1 seed; thesis: 150 epochs, 3 seeds, TRUCK)"
  models: [patch_pca, cosma_spectral, cosma_spatial]
  seeds: [0]
  include_thesis_models: false
  notes:
    - "REDUCED: 15 of the thesis's 150 epochs, one seed; one joint model for the six BEAMS components; component-wise errors averaged."
    - "BEAMS stands in for TRUCK (spatial CoSMA 1.60, spectral 0.16): the thesis numbers are only indicative. PCA per component: table beams (0.024)."
