# @package _global_
# REDUCED setting of Table 8.2 for the fixed-connectivity baselines (not the thesis setting): the
# papers' 300 epochs (each model's model.train), but the horse alone and one seed (thesis: the three
# animals, 3 seeds). Per-animal PCA stands beside them as the floor. On one CPU core per job
# (2026-12-24): CoMA ~1 s, Neural3DMM ~2 s, SubdivNet-AE ~18 s per epoch (~90 min for its 300).
# The defaults (since 2026-12-25, from this table and table_8_2_baselines_horse_seeds_reduced): batch
# 4 (9 Adam steps per epoch), Neural3DMM with its authors' lr x 0.99 per epoch. The controls: *_batch16
# the papers' batch (3 steps per epoch; the former defaults), coma_lr_decay / neural3dmm_constant_lr
# the decay switched on / off. SubdivNet-AE 79 min at batch 4, ~99 at 16.
# MeshConv (24 s per epoch, 2 h for 300) is left out: after 50 epochs it is at 7.84, the thesis's 7.3.
defaults:
  - override /dataset: gallop_horse
table:
  name: table_8_2_baselines_horse_reduced
  thesis_table: "8.2"
  title: "Table 8.2, baselines on the horse at the papers' 300 epochs, REDUCED (horse only, 1 seed; thesis: 3 animals, 3 seeds)"
  datasets: [gallop_horse]
  models: [pca, coma_batch16, coma, coma_lr_decay, neural3dmm_batch16_constant_lr, neural3dmm_constant_lr, neural3dmm_batch16, neural3dmm, subdivnet_batch16, subdivnet]
  seeds: [0]
  columns: [horse]
  include_thesis_models: false
  notes:
    - "REDUCED: the horse alone, one seed; 300 epochs, lr 1e-3, each model's paper loss (CoMA, Neural3DMM: L1; SubdivNet-AE: MSE); batch 4 (the defaults: 9 Adam steps per epoch on the 34 training frames, 2,700 in all) or the papers' 16 (the batch-16 rows: 3 per epoch); the lr-decay rows: the Neural3DMM authors' x 0.99 per epoch (1e-3 to 4.9e-5; Neural3DMM's default). Every model fits its training frames no better than its test frames (benchmarks/bench_generalization_gap.py, train / test: CoMA at batch 16 5.68 / 6.16, at batch 4 3.98 / 4.24, Neural3DMM at batch 16 constant 6.58 / 7.19, batch 4 constant 6.68 / 6.99, SubdivNet-AE at batch 16 18.0 / 18.4, at batch 4 11.5 / 11.6): the gap to the thesis is optimization, not generalization. With the decay Neural3DMM fits further and generalizes a little less (4.43 / 5.33; batch 4 2.75 / 3.43, below the thesis's 4.7); CoMA with it does not (4.19 / 4.72 against 3.98 / 4.24). Loss curves: MLflow experiment table_8_2_baselines_horse_reduced."
    - "One model per animal (§8.1); whole-mesh standardization; RecErr on the irregular meshes in [-1, 1]. The SubdivNet-AE runs on the SR remeshing of conf/remesh/gallop_horse and is evaluated on the irregular mesh, as CoSMA."
