# @package _global_
# Table 8.2 (§8.2.1): GALLOP, one model per animal for the baselines.
defaults:
  - override /dataset: gallop
table:
  name: table_8_2
  thesis_table: "8.2"
  title: "Table 8.2: reconstruction errors on GALLOP"
  datasets: [gallop]
  models: [pca, fc_ae]
  seeds: [0, 1, 2]
  columns: [horse, camel, elephant]
  notes:
    - "RecErr, eq. (8.1), meshes normalized into [-1, 1]; mean ± std over 3 seeds."
train:
  epochs: 100
  batch_size: 8
tracking:
  log_checkpoint: false  # the FC-AE of the elephant alone is ~130 MB per seed
