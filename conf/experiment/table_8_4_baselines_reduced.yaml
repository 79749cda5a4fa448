# @package _global_
# REDUCED setting of Table 8.4 for the fixed-connectivity baselines on BEAMS (not a thesis setting:
# the thesis runs no baseline on TRUCK): 30 epochs, one seed, one model per component (630
# training frames each, 158 Adam steps of 4 per epoch at the defaults). MeshConv and the SubdivNet-AE are left out here
# (MeshConv ~400 s per BEAMS epoch on one core); `snakemake -c2 table_8_4` has all four.
defaults:
  - beams
  - _self_
model:
  train:
    epochs: 30
table:
  name: table_8_4_baselines_reduced
  thesis_table: "8.4"
  title: "Table 8.4 on BEAMS, CoMA and Neural3DMM in a REDUCED setting (30 epochs, 1 seed; one model per component)"
  models: [coma, neural3dmm]
  seeds: [0]
  include_thesis_models: false
  notes:
    - "REDUCED: 30 epochs (the papers: 300), one seed, the defaults otherwise (lr 1e-3, L1 loss, batch 4; Neural3DMM with its authors' lr x 0.99 per epoch), one model per BEAMS component; component-wise errors averaged; compare with PCA per component (0.024) and the patch PCA of table_8_4."
