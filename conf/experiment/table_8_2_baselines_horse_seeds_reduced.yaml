# @package _global_
# REDUCED setting of Table 8.2 (not the thesis setting): the horse alone, the papers' 300 epochs,
# the thesis's 3 seeds, for the two baselines at the settings table_8_2_baselines_horse_reduced found best
# at seed 0 (CoMA at batch 4; Neural3DMM at batch 4 with its authors' lr decay; the defaults since
# 2026-12-25) beside the former defaults (batch 16, constant lr): is the gain larger than the spread
# over seeds? It is (2026-12-24). Its seed-0 runs are that table's runs.
defaults:
  - override /dataset: gallop_horse
table:
  name: table_8_2_baselines_horse_seeds_reduced
  thesis_table: "8.2"
  title: "Table 8.2, CoMA and Neural3DMM on the horse at the papers' 300 epochs, 3 seeds, REDUCED (horse only; thesis: 3 animals)"
  datasets: [gallop_horse]
  models: [pca, coma_batch16, coma, neural3dmm_batch16_constant_lr, neural3dmm]
  seeds: [0, 1, 2]
  columns: [horse]
  include_thesis_models: false
  notes:
    - "REDUCED: the horse alone (thesis: the three animals); 300 epochs, 3 seeds, lr 1e-3, L1 loss. Batch 16: 3 Adam steps per epoch on the 34 training frames; batch 4: 9. The lr-decay row: the Neural3DMM authors' x 0.99 per epoch (1e-3 to 4.9e-5). Every run fits its training frames about as badly as its test frames (benchmarks/bench_generalization_gap.py --seed S, train / test, seeds 0 / 1 / 2): CoMA at batch 16 5.68 / 6.16, 6.45 / 6.92, 6.75 / 7.54; batch 4 3.98 / 4.24, 3.12 / 3.56, 4.41 / 4.56; Neural3DMM at batch 16 constant 6.58 / 7.19, 8.46 / 8.67, 6.50 / 7.89; batch 4 + decay 2.75 / 3.43, 2.60 / 3.28, 2.72 / 3.63: still underfit, CoMA at batch 4 above the thesis's 3.2 on its own training frames. Loss curves: MLflow experiment table_8_2_baselines_horse_seeds_reduced."
    - "One model per animal (§8.1); whole-mesh standardization; RecErr on the irregular meshes in [-1, 1], mean ± std over the 3 seeds."
