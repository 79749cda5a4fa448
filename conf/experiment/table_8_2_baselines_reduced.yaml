# @package _global_
# REDUCED setting of Table 8.2 for the fixed-connectivity baselines (not the thesis setting): 50
# epochs instead of the papers' 300 (the thesis gives no baseline schedule), one seed, one model
# per animal. On one CPU core per job (benchmarks/bench_baselines_epoch.py, s/epoch horse / camel /
# elephant): CoMA 1.0 / 3.5 / 7.3, Neural3DMM 1.9 / 6.2 / 20.9, MeshConv 24 / 67 / not run;
# SubdivNet-AE (SR meshes): ~15 per animal. The thesis setting is `snakemake -c2 table_8_2` (300 epochs, 3 seeds).
# The SubdivNet-AE at batch 16, the setting this table was measured with (2026-12-15; the default is
# batch 4 since 2026-12-25). CoMA and Neural3DMM, measured here then with MSE at batch 16 (README), left
# it when L1, batch 4 and Neural3DMM's lr decay became their defaults: table_8_2_baselines_per_animal
# has them at the papers' 300 epochs.
defaults:
  - override /dataset: gallop
model:
  train:
    epochs: 50
table:
  name: table_8_2_baselines_reduced
  thesis_table: "8.2"
  title: "Table 8.2, baselines in a REDUCED setting (50 epochs, 1 seed; papers: 300 epochs; thesis: 3 seeds)"
  datasets: [gallop]
  models: [subdivnet_batch16, meshconv]
  seeds: [0]
  columns: [horse, camel, elephant]
  include_thesis_models: false
  notes:
    - "REDUCED: 50 epochs (150 Adam steps of 16 frames: 34 training frames per animal), one seed; lr 1e-3; the MSE loss. Loss curves: MLflow experiment table_8_2_baselines_reduced (train_loss/<animal>)."
    - "One model per animal (§8.1); whole-mesh standardization; RecErr on the irregular meshes in [-1, 1]. Compare with per-animal PCA (0.069 / 0.204 / 1.22) and the patch PCA (1.00 / 4.93 / 19.7) of table_8_2."
    - "MeshConv is not run on the elephant (model.max_vertices = 30,000), as in the thesis (> 20 M parameters, out of a 40 GB GPU)."
