# @package _global_
# Main job, BEAMS (generated TRUCK stand-in): PCA and the FC-AE, one model per component, 3 seeds.
defaults:
  - override /dataset: beams
table:
  name: beams
  thesis_table: "8.4"
  title: "BEAMS reconstruction error, main job (thesis column: TRUCK, Table 8.4)"
  datasets: [beams]
  models: [pca, fc_ae]
  seeds: [0, 1, 2]
  thesis_columns: {beams: truck}
  include_thesis_models: false
  notes:
    - "RecErr, eq. (8.1), per component mesh (sum over its vertices), averaged over components and test frames as Table 8.4 does."
    - "BEAMS is generated here as a stand-in for the unavailable TRUCK data: the thesis numbers are for TRUCK and only indicative."
train:
  epochs: 100  # as table_8_4: the two tables share their runs
  batch_size: 64
