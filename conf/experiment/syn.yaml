# @package _global_
# Main job, SYN: PCA and the FC-AE on SYN (§7.1.4), 3 seeds; numbers x100 as in Table 8.5.
defaults:
  - override /dataset: syn
table:
  name: syn
  thesis_table: "8.5"
  title: "SYN reconstruction error (x100), main job"
  datasets: [syn]
  models: [pca, fc_ae]
  seeds: [0, 1, 2]
  scale: 100
  thesis_columns: {syn: syn}
  notes:
    - "RecErr, eq. (8.1): sum over the 153 vertices of squared distances, meshes in [-1, 1]; printed x100 like Table 8.5."
    - "mean ± std over seeds of the mean test-set RecErr; thesis column: Table 8.5 (§8.2.1)."
train:
  epochs: 60
  batch_size: 16
