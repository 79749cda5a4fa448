# @package _global_
# Table 8.2 (§8.2.1): GALLOP, one model per animal for the baselines.
defaults:
  - override /dataset: gallop
table:
  name: table_8_2
  thesis_table: "8.2"
  title: "Table 8.2: reconstruction errors on GALLOP"
  datasets: [gallop]
  models: [pca, fc_ae, patch_pca]
  seeds: [0, 1, 2]
  columns: [horse, camel, elephant]
  notes:
    - "RecErr, eq. (8.1), on the irregular meshes normalized into [-1, 1]; mean ± std over 3 seeds; split 34 train / 14 test frames per animal (§8.2.1)."
    - "PCA and FC-AE: one model per animal (§8.1). Patch PCA: ONE model for all three animals — a PCA (hr_p = 10) of the zero-mean level-4 patches of our SR remeshings (conf/remesh/gallop_*), reconstructions carried back to the irregular meshes; its error includes the remeshing error of Table 7.1."
train:
  epochs: 100
  batch_size: 8
tracking:
  log_checkpoint: false  # the FC-AE of the elephant alone is ~130 MB per seed
