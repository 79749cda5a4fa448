# @package _global_
# A REDUCED convergence study of the CCLB-AE (not a thesis table): why does a shortened run stay
# 40-60x above the thesis's GALLOP numbers? The Table 8.2 model (F = 40, k2 = 26) on the GALLOP horse
# alone, 24 epochs with the authors' optimizer (Adam, beta2 = 0.99) and schedule compressed 6.25x
# (lr 1e-3, x0.7 after epochs 9 and 18, where 150 epochs decay after 55 and 110), one seed, true
# maps, the test RecErr measured every 2 epochs (train.test_every) beside the training loss. Its
# first 9 epochs are a constant-lr run (the batch order depends on (seed, epoch) only). Beside it
# the same with torch's default beta2 = 0.999 (cclb_ae_torch_adam, what our CCLB-AE runs used
# before), whose epoch 6 is fig_8_13_reduced's k2 = 26 point. `snakemake -c2 cclb_schedule_reduced`
# (~35 min per model at ~85 s per horse epoch on a slow 2-core host).
defaults:
  - override /dataset: gallop_horse
model:
  train:
    epochs: 24
    lr_decay: 0.7
    lr_decay_every: 9
    test_every: 2
table:
  name: cclb_schedule_reduced
  title: "CCLB-AE convergence, REDUCED: GALLOP horse, 24 epochs with the 150-epoch schedule compressed 6.25x (1 seed)"
  datasets: [gallop_horse]
  models: [cclb_ae, cclb_ae_torch_adam]
  seeds: [0]
  columns: [horse]
  thesis_columns: {horse: null}
  include_thesis_models: false
  notes:
    - "REDUCED: 24 epochs (34 training frames, one per step: 816 steps) with the learning rate decayed x0.7 after epochs 9 and 18 — the thesis's 150-epoch schedule (decays after 55 and 110) compressed 6.25x; Adam beta2 = 0.99 as the authors' configs; one seed. The test curve (RecErr every 2 epochs) is in run.json (test_rec_err_history), MLflow (test_rec_err) and figures/loss_curve.png."
    - "Thesis: the CCLB-AE trained on the three animals reaches 0.1 on the horse after 150 epochs (Table 8.2); per-animal PCA on the horse: 0.069."
