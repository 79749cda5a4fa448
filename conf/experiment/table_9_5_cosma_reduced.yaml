# @package _global_
# Table 9.5 with the spatial CoSMA's space, REDUCED (not the thesis setting): 10 epochs of the
# thesis's 150, one seed — what fits a session on 2 CPU cores (22 min). Same protocol as table_9_5,
# whose CoSMA blocks train at the thesis setting.
defaults:
  - table_9_5
  - _self_
model:
  train:
    epochs: 10
table:
  name: table_9_5_cosma_reduced
  title: "Table 9.5 on BEAMS in the spatial CoSMA's space, REDUCED (10 of 150 epochs, 1 seed)"
  models: [cosma_spatial]
  seeds: [0]
