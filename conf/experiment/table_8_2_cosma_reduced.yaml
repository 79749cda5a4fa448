# @package _global_
# REDUCED setting of Table 8.2 for the CoSMAs (not the thesis setting): 30 epochs instead of 150,
# one seed. An epoch is three passes over the patches (one per rotation, as the authors) in
# batches of ~100 patches: 12-17 s per GALLOP epoch on 2 free CPU cores, so ~8 min per model.
# At epoch 30 the spectral CoSMA's training loss is 2 % above its epoch-150 value (seed 0,
# 2026-12-20: 1.82e-4 against 1.78e-4); the spatial one's is still falling.
# The thesis setting is `snakemake -c2 table_8_2` with cosma_spatial / cosma_spectral added.
defaults:
  - override /dataset: gallop
model:
  train:
    epochs: 30
table:
  name: table_8_2_cosma_reduced
  thesis_table: "8.2"
  title: "Table 8.2, CoSMAs in a REDUCED setting (30 epochs = 90 rotation passes, 1 seed; thesis: 150 epochs, 3 seeds)"
  datasets: [gallop]
  models: [cosma_spatial, cosma_spectral, cosma_spectral_scaled]
  seeds: [0]
  columns: [horse, camel, elephant]
  include_thesis_models: false
  notes:
    - "REDUCED: 30 of the thesis's 150 epochs (each three passes, one per patch rotation, batches of ~100 patches), one seed; lr 1e-3 (spatial) / 1e-4 (spectral) as the thesis. Loss curves: MLflow experiment table_8_2_cosma_reduced (train_loss, train_loss/<animal>)."
    - "One model for all three animals; RecErr on the irregular meshes after carrying the SR reconstruction back; compare with the patch PCA and the per-animal PCA of table_8_2 (same remeshing)."
