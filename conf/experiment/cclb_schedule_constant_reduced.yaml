# @package _global_
# The control of cclb_schedule_reduced (REDUCED, not a thesis table): the same CCLB-AE run on the
# GALLOP horse (24 epochs, authors' Adam, seed 0, test RecErr every 2 epochs) at a constant
# learning rate of 1e-3, to tell the decays' share of the loss's fall from plain further training.
# Its first 9 epochs are those of cclb_schedule_reduced's cclb_ae run.
# `snakemake -c2 cclb_schedule_constant_reduced` (~37 min at ~85 s per horse epoch on a slow host).
defaults:
  - cclb_schedule_reduced
  - _self_
model:
  train:
    lr_decay_every: 0
table:
  name: cclb_schedule_constant_reduced
  title: "CCLB-AE convergence control, REDUCED: GALLOP horse, 24 epochs at a constant learning rate (1 seed)"
  models: [cclb_ae]
  notes:
    - "REDUCED: 24 epochs at lr 1e-3 throughout (the control of cclb_schedule_reduced, which decays x0.7 after epochs 9 and 18); Adam beta2 = 0.99; one seed. Test curve in run.json (test_rec_err_history), MLflow (test_rec_err) and figures/loss_curve.png."
    - "Thesis: the CCLB-AE trained on the three animals reaches 0.1 on the horse after 150 epochs (Table 8.2); per-animal PCA on the horse: 0.069."
