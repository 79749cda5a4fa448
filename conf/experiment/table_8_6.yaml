# @package _global_
# Table 8.6 (§8.2.2): GALLOP with the elephant excluded from training ("only testing"): joint models
# trained on horse and camel reconstruct the unseen elephant's test frames.
defaults:
  - override /dataset: gallop
dataset:
  test_only: [elephant]
table:
  name: table_8_6
  thesis_table: "8.6"
  title: "Table 8.6: GALLOP reconstruction errors with the elephant only in the test set"
  datasets: [gallop]
  models: [pca, patch_pca, cosma_spatial, cosma_spectral]
  seeds: [0, 1, 2]
  columns: [horse, camel, elephant]
  notes:
    - "RecErr, eq. (8.1), on the irregular meshes normalized into [-1, 1]; test frames 35-48 of each animal."
    - "Elephant: never trained on; a joint model learns only its SR mesh (patch tables) at test time. A per-animal PCA cannot reconstruct an unseen connectivity (–)."
    - "Patch PCA trained on the horse and camel patches only (hr_p = 10); compare with its elephant column in table_8_2 (elephant seen)."
