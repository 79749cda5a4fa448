# @package _global_
# Table 8.8 on the GALLOP horse (REDUCED, not the thesis setting): the unsupervised CCLB-AE, the
# global-pooling baseline and a control (the unsupervised model's training with the true maps,
# cclb_ae_unsupervised_true_maps), with the authors' settings of today (Adam beta2 = 0.99,
# dropout 0.5, L = L1 + 10 L2), 48 epochs with the 150-epoch schedule compressed 3.1x (x0.7 after
# epochs 18 and 36), one seed, the test RecErr every 6 epochs. table_8_8_reduced's runs (15 epochs
# at a constant rate) predate beta2 = 0.99 and the dropout.
# `snakemake -c2 table_8_8_unsupervised_schedule_reduced` (~25 min per model at ~30 s per epoch on
# a fast 2-core host).
defaults:
  - table_8_8_reduced
  - _self_
model:
  train:
    epochs: 48
    lr_decay: 0.7
    lr_decay_every: 18
    test_every: 6
table:
  name: table_8_8_unsupervised_schedule_reduced
  title: "Table 8.8, REDUCED: unsupervised CCLB-AE, global pooling and the true-map control, GALLOP horse, 48 epochs, the 150-epoch schedule compressed 3.1x (1 seed)"
  models: [global_pooling, cclb_ae_unsupervised, cclb_ae_unsupervised_true_maps]
  notes:
    - "REDUCED: 48 of 150 epochs (34 training frames, one per step: 1,632 steps), lr 1e-3 decayed x0.7 after epochs 18 and 36 (the thesis's schedule: after 55 and 110); Adam beta2 = 0.99, dropout 0.5, lambda_rec = 10; one seed; the horse only. Test curve in run.json (test_rec_err_history), MLflow (test_rec_err) and figures/loss_curve.png."
    - "RecErr, eq. (8.1), on the irregular test meshes in [-1, 1], measured vertex by vertex against the true mesh although training saw only the estimated maps. Per-animal PCA on the horse: 0.069; the training mean shape 108.7, PCA with 1 / 2 / 4 / 8 components 58.4 / 6.17 / 3.74 / 0.788 (benchmarks/bench_linear_floor.py)."
