# @package _global_
# REDUCED setting of Table 8.2 for the CoSMAs (not the thesis setting): 10 epochs instead of 150,
# one seed. An epoch is three passes over the patches (one per rotation, as the authors) in
# batches of ~100 patches: on 2 CPU cores several hours for both models (the spatial one passed
# over the horse's 34 frames in ~60 s per pass on one loaded core).
# The thesis setting is `snakemake -c2 table_8_2` with cosma_spatial / cosma_spectral added.
defaults:
  - override /dataset: gallop
model:
  train:
    epochs: 10
table:
  name: table_8_2_cosma_reduced
  thesis_table: "8.2"
  title: "Table 8.2, CoSMAs in a REDUCED setting (10 epochs = 30 rotation passes, 1 seed; thesis: 150 epochs, 3 seeds)"
  datasets: [gallop]
  models: [cosma_spatial, cosma_spectral]
  seeds: [0]
  columns: [horse, camel, elephant]
  include_thesis_models: false
  notes:
    - "REDUCED: 10 of the thesis's 150 epochs (each three passes, one per patch rotation, batches of ~100 patches), one seed; lr 1e-3 (spatial) / 1e-4 (spectral) as the thesis. Loss curves: MLflow experiment table_8_2_cosma_reduced (train_loss, train_loss/<animal>)."
    - "One model for all three animals; RecErr on the irregular meshes after carrying the SR reconstruction back; compare with the patch PCA (1.00 / 4.93 / 19.7) and per-animal PCA (0.069 / 0.204 / 1.22) of table_8_2."
