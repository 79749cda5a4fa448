# @package _global_
# Table 8.8's unsupervised CCLB-AE on the GALLOP horse at the thesis's setting for ONE seed and one
# animal (the thesis: 3 seeds, three animals): 150 epochs, Adam lr 1e-3, betas (0.9, 0.99), x0.7
# after epochs 55 and 110, dropout 0.5, L = L1 + 10 L2, the estimated maps (descriptors + ZoomOut),
# the test RecErr every 10 epochs. It answers what table_8_8_unsupervised_schedule_reduced (48
# epochs: 3.28) could only bound: does the gap to the thesis's 1.2 close at the thesis's length?
# Beside it the same training with the deformation-refined frame maps (cclb_ae_unsupervised_deformed_maps,
# 2.64 against 3.30 over three seeds at 48 epochs): does that gain hold at the thesis's length?
# `snakemake -c2 table_8_8_horse_thesis_setting` (~75 min per model at ~30 s per epoch on a fast 2-core host).
defaults:
  - table_8_8
  - _self_
model:
  train:
    test_every: 10
table:
  name: table_8_8_horse_thesis_setting
  title: "Table 8.8's unsupervised CCLB-AE on the GALLOP horse at the thesis's 150 epochs and schedule, default and deformation-refined frame maps (1 seed)"
  datasets: [gallop_horse]
  models: [cclb_ae_unsupervised, cclb_ae_unsupervised_deformed_maps]
  seeds: [0]
  columns: [horse]
  notes:
    - "The thesis's setting for one seed (the thesis: 3) and one animal: 150 epochs (34 training frames, one per step: 5,100 steps), lr 1e-3 decayed x0.7 after epochs 55 and 110, Adam beta2 = 0.99, dropout 0.5, lambda_rec = 10. Test curve in run.json (test_rec_err_history), MLflow (test_rec_err) and figures/loss_curve.png where the run trained under this table; the run of 2026-12-22 trained under table_8_8 (before a shared run went to the table asking for a curve) and its curve comes from its 10-epoch checkpoints (README)."
    - "cclb_ae_unsupervised_deformed_maps: the same training with the frame maps of ZoomOut to k = 300 ended by the deformation refinement (meshae.correspondence.maps.deformation_refined_p2p; their targets Pi V lie 3.05 / 2.40 from the true train / test meshes against the default maps' 5.03 / 4.70). Seed 0 (2026-12-24): 2.62 against the default maps' 3.22 (2026-12-22)."
    - "RecErr, eq. (8.1), on the irregular test meshes in [-1, 1], measured vertex by vertex against the true mesh although training saw only the estimated maps. Thesis: 1.2 +- 0.1 (Table 8.8); per-animal PCA on the horse: 0.069."
