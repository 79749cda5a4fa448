# @package _global_
# REDUCED setting of Table 8.2 for CoMA and Neural3DMM (not the thesis setting): the three animals and
# the papers' 300 epochs at the defaults (batch 4; Neural3DMM with its authors' lr x 0.99 per epoch),
# but one seed of the thesis's three. One job per animal (the per-animal datasets, as Table 8.8), so
# two cores train two animals at once; the horse runs are table_8_2_baselines_horse_reduced's (same
# hashes). Seconds per epoch at batch 4, two jobs on 2 cores (2026-12-25, horse / camel / elephant):
# CoMA 2.0 / 5.9 / 10-14, Neural3DMM ~3.5 / 18 / 28.6; ~3.5 h in all, Neural3DMM on the elephant 2 h 20 min.
defaults:
  - override /dataset: gallop_horse
table:
  name: table_8_2_baselines_seed0_reduced
  thesis_table: "8.2"
  title: "Table 8.2, CoMA and Neural3DMM per animal at the papers' 300 epochs, seed 0, REDUCED (1 of the thesis's 3 seeds)"
  datasets: [gallop_horse, gallop_camel, gallop_elephant]
  models: [pca, coma, neural3dmm]
  seeds: [0]
  columns: [horse, camel, elephant]
  include_thesis_models: false
  notes:
    - "REDUCED: one seed (thesis: 3). Otherwise the defaults: 300 epochs, lr 1e-3, L1 loss, batch 4 (9 Adam steps per epoch on the 34 training frames per animal); Neural3DMM with its authors' lr x 0.99 per epoch. The thesis gives no batch size or schedule for its baselines: these are the settings that measured best on the horse over 3 seeds (table_8_2_baselines_horse_seeds_reduced). Loss curves: MLflow experiment table_8_2_baselines_seed0_reduced."
    - "One model per animal (§8.1); whole-mesh standardization; RecErr on the irregular meshes in [-1, 1]."
