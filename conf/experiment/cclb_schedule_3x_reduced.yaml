# @package _global_
# How the CCLB-AE's error scales with the number of Adam steps at a fixed schedule shape (REDUCED,
# not a thesis table): cclb_schedule_reduced's run (GALLOP horse, 24 epochs, x0.7 after epochs 9
# and 18) with every phase 3x longer — 72 epochs, x0.7 after epochs 27 and 54 — which is 3 passes
# over the training frames per epoch of the 24-epoch run: the step count a model of the three
# animals takes (102 frames per epoch against the horse's 34). Between it (816 steps) and
# cclb_horse_thesis_schedule (5,100 steps) it gives the third point of the error against steps.
# `snakemake -c2 cclb_schedule_3x_reduced` (~26 min at ~21 s per horse epoch on a fast 2-core host).
defaults:
  - cclb_schedule_reduced
  - _self_
model:
  train:
    epochs: 72
    lr_decay_every: 27
    test_every: 6
table:
  name: cclb_schedule_3x_reduced
  title: "CCLB-AE convergence, REDUCED: GALLOP horse, 72 epochs, the 150-epoch schedule compressed 2.08x (1 seed)"
  models: [cclb_ae]
  notes:
    - "REDUCED: 72 epochs (34 training frames, one per step: 2,448 steps) with the learning rate decayed x0.7 after epochs 27 and 54 — cclb_schedule_reduced's 24-epoch schedule with 3x the steps in every phase; Adam beta2 = 0.99; one seed. Test curve (RecErr every 6 epochs) in run.json (test_rec_err_history), MLflow (test_rec_err) and figures/loss_curve.png."
    - "Thesis: the CCLB-AE trained on the three animals reaches 0.1 on the horse after 150 epochs (Table 8.2); per-animal PCA on the horse: 0.069."
