# @package _global_
# Table 8.2's CoMA and Neural3DMM rows, one job per animal (the per-animal datasets, as Table 8.8), so
# two cores train two animals at once: the papers' 300 epochs at the defaults (batch 4, L1 loss;
# Neural3DMM with its authors' lr x 0.99 per epoch), the thesis's 3 seeds. The thesis gives no
# settings for its baselines: these are the ones that measured best on the horse over 3 seeds
# (table_8_2_baselines_horse_seeds_reduced). Every run is table_8_2's (which trains its
# one-model-per-animal models per animal too) and the horse runs the horse tables' (same hashes):
# this table is Table 8.2's baseline rows alone.
# Seconds per epoch at batch 4, two jobs on 2 cores (2026-12-25, horse / camel / elephant):
# CoMA 2.0 / 5.9 / 10-14, Neural3DMM ~3.5 / 18 / 22-29; ~3.5 h per seed, Neural3DMM on the elephant ~1 h 50 min.
# Single runs: snakemake -c1 results/evaluate/table_8_2_baselines_per_animal/gallop_<animal>/<model>/seed<k>/summary.json
defaults:
  - override /dataset: gallop_horse
table:
  name: table_8_2_baselines_per_animal
  thesis_table: "8.2"
  title: "Table 8.2, CoMA and Neural3DMM per animal at the papers' 300 epochs (batch 4; the thesis gives no baseline settings)"
  datasets: [gallop_horse, gallop_camel, gallop_elephant]
  models: [pca, coma, neural3dmm]
  seeds: [0, 1, 2]
  columns: [horse, camel, elephant]
  include_thesis_models: false
  notes:
    - "The defaults: 300 epochs, lr 1e-3, L1 loss, batch 4 (9 Adam steps per epoch on the 34 training frames per animal); Neural3DMM with its authors' lr x 0.99 per epoch. The thesis gives no batch size or schedule for its baselines: these are the settings that measured best on the horse over 3 seeds (table_8_2_baselines_horse_seeds_reduced). Loss curves: MLflow experiment table_8_2_baselines_per_animal."
    - "One model per animal (§8.1); whole-mesh standardization; RecErr on the irregular meshes in [-1, 1], mean ± std over the 3 seeds."
