# @package _global_
# Table 8.3 (§8.2.1): FAUST unknown poses / unknown individuals, SCAPE. FAUST is not
# redistributable: put its registrations under data/raw/faust first.
defaults:
  - override /dataset: faust_unknown_poses
table:
  name: table_8_3
  thesis_table: "8.3"
  title: "Table 8.3: reconstruction errors on FAUST and SCAPE"
  datasets: [faust_unknown_poses, faust_unknown_individuals, scape]
  models: [pca, fc_ae]
  seeds: [0, 1, 2]
  columns: [faust_unknown_poses, faust_unknown_individuals, scape]
  thesis_columns: {scape: scape_unknown_poses}
train:
  epochs: 100
  batch_size: 8
