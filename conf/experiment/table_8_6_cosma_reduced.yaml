# @package _global_
# REDUCED setting of Table 8.6 for the CoSMAs (not the thesis setting): 30 of 150 epochs, one seed,
# the elephant unseen, on OUR remeshing. The same protocol as table_8_6_authors_sr_reduced, which
# trains on the original authors' SR frames: side by side they separate the SR data from the model
# (README, "Our CoSMAs on GALLOP"). The thesis setting is table_8_6.
defaults:
  - override /dataset: gallop
dataset:
  test_only: [elephant]
model:
  train:
    epochs: 30
table:
  name: table_8_6_cosma_reduced
  thesis_table: "8.6"
  title: "Table 8.6, CoSMAs in a REDUCED setting (30 epochs, 1 seed; thesis: 150 epochs, 3 seeds), elephant unseen"
  datasets: [gallop]
  models: [patch_pca, cosma_spectral, cosma_spatial]
  seeds: [0]
  columns: [horse, camel, elephant]
  include_thesis_models: false
  notes:
    - "REDUCED: 30 of the thesis's 150 epochs, one seed; trained on horse and camel, the elephant never seen."
    - "RecErr on the irregular meshes; model_mse is the mean squared error per SR vertex, comparable with table_8_6_authors_sr_reduced (the authors' SR frames) and with the authors' published log."
