# @package _global_
# The CCLB-AE on the GALLOP horse at the thesis's training length (not a thesis table, one seed):
# the Table 8.2 model (F = 40, k2 = 26, true maps) trained on the horse alone for the full
# 150 epochs with the authors' schedule (Adam lr 1e-3, betas (0.9, 0.99), x0.7 after epochs 55 and
# 110), the test RecErr measured every 10 epochs. It answers what cclb_schedule_reduced could only
# bound: does the 15x gap of a 24-epoch run to the thesis's horse (0.1) close with the thesis's
# 6.25x longer phases? The thesis's 0.1 is the three-animal model's (Table 8.2); this one sees the
# horse only. `snakemake -c2 cclb_horse_thesis_schedule` (~75 min at ~28 s per horse epoch on a
# fast 2-core host, 3.5 h on a slow one).
defaults:
  - cclb_schedule_reduced
  - _self_
model:
  train:
    epochs: 150
    lr_decay_every: 55
    test_every: 10
table:
  name: cclb_horse_thesis_schedule
  title: "CCLB-AE on the GALLOP horse alone at the thesis's 150 epochs and schedule (1 seed)"
  models: [cclb_ae]
  notes:
    - "150 epochs (34 training frames, one per step: 5,100 steps), lr 1e-3 decayed x0.7 after epochs 55 and 110, Adam beta2 = 0.99 as the authors' configs; ONE seed (the thesis: 3); a model of the horse alone, where the thesis's Table 8.2 model learns the three animals together. Test curve (RecErr every 10 epochs) in run.json (test_rec_err_history), MLflow (test_rec_err) and figures/loss_curve.png."
    - "Thesis: the CCLB-AE trained on the three animals reaches 0.1 on the horse after 150 epochs (Table 8.2); per-animal PCA on the horse: 0.069."
