# @package _global_
# Table 8.8's true-map control on the GALLOP horse (REDUCED, not the thesis setting) at a second
# seed: cclb_ae_unsupervised_true_maps exactly as in table_8_8_unsupervised_schedule_reduced
# (48 epochs, x0.7 after epochs 18 and 36, L1 + 10 L2, dropout 0.5, beta2 = 0.99; seed 0 is that
# table's run, reused by its hash), seeds 0 and 1: is the half of its test error common to all
# test frames (0.73 of 1.42 at seed 0) the same at another seed, i.e. systematic, or seed noise?
# `snakemake -c2 table_8_8_true_map_seeds_reduced` (~25-30 min for seed 1 at ~33 s per epoch), then
# `benchmarks/bench_seed_ensemble.py` on the two runs (README).
defaults:
  - table_8_8_unsupervised_schedule_reduced
  - _self_
table:
  name: table_8_8_true_map_seeds_reduced
  title: "Table 8.8 control, REDUCED: the unsupervised CCLB-AE's training with the true maps, GALLOP horse, 48 epochs, the 150-epoch schedule compressed 3.1x (2 seeds)"
  models: [cclb_ae_unsupervised_true_maps]
  seeds: [0, 1]
