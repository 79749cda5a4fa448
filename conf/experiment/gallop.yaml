# @package _global_
# Main job, GALLOP (when the shared real meshes are present): the per-animal PCA baseline.
defaults:
  - override /dataset: gallop
table:
  name: gallop
  thesis_table: "8.2"
  title: "GALLOP reconstruction error, main job"
  datasets: [gallop]
  models: [pca]
  seeds: [0, 1, 2]
  columns: [horse, camel, elephant]
  include_thesis_models: false
  notes:
    - "RecErr, eq. (8.1), on the irregular meshes normalized with each animal's global min/max into [-1, 1]; temporal split (first 70% train, 34 of 48)."
    - "PCA is fitted per animal (16 components): on this split the test frames lie close to the span of the training frames (DESIGN.md)."
