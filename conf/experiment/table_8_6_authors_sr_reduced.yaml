# @package _global_
# REDUCED control of Table 8.6 (not the thesis setting): the spectral CoSMA trained 30 of 150 epochs,
# one seed, on the ORIGINAL AUTHORS' SR frames of horse and camel (conf/dataset/gallop_authors_sr.yaml),
# the elephant unseen. The authors' published run of this protocol (spectral_cosma,
# experiments/gallop_r4_2203, 150 epochs, seed 1) reports its SR-level MSE per animal: the
# model_mse column here is the same quantity. Its loss is flat from epoch ~15, ours from ~30
# (README, "Our CoSMAs on GALLOP"), so 30 epochs are within a few % of converged.
defaults:
  - override /dataset: gallop_authors_sr
dataset:
  test_only: [elephant_sr4]
model:
  train:
    epochs: 30
table:
  name: table_8_6_authors_sr_reduced
  thesis_table: "8.6"
  title: "Table 8.6 control, REDUCED (30 epochs, 1 seed): CoSMA on the authors' SR frames, elephant unseen"
  datasets: [gallop_authors_sr]
  models: [patch_pca, cosma_spectral, cosma_spatial]
  seeds: [0]
  columns: [horse, camel, elephant]
  include_thesis_models: false
  notes:
    - "REDUCED: 30 of the thesis's 150 epochs, one seed. Trained on the authors' SR frames (SOURCES.md 1c) of horse and camel, frames 1-34; the elephant never seen."
    - "RecErr here is on the authors' SR meshes (no irregular mesh: identity maps), so it is not comparable with Table 8.6's RecErr on the irregular meshes; model_mse (mean squared vertex error per SR vertex) is the authors' logged 'Mean Squared Error': horse 0.88e-4, camel 1.03e-4, elephant (unseen) 1.69e-4 on their test frames."
