# @package _global_
# REDUCED setting of Fig. 8.11 (conf/experiment/fig_8_11.yaml), not the thesis setting: 10 of the
# thesis's 150 epochs (each three passes, one per patch rotation, batches of ~100 patches), one
# seed, the GALLOP horse as the stand-in for FAUST. About 2 min per model on one free CPU core.
defaults:
  - fig_8_11
  - _self_
model:
  train:
    epochs: 10
table:
  name: fig_8_11_reduced
  title: "Fig. 8.11, CoSMA ablation in a REDUCED setting (10 of 150 epochs, 1 seed; GALLOP horse; thesis: FAUST unknown poses)"
  notes:
    - "REDUCED: 10 of the thesis's 150 epochs, one seed. Loss curves: MLflow experiment fig_8_11_reduced (train_loss)."
    - "The thesis's values (FAUST unknown poses, RecErr, 150 epochs): spatial / spectral CoSMA w/o surface-aware loss 4.06 / 1.08; K = 4: – / 1.04; 2^3 and 2^4 channels 2.72 / 1.05; hr_p = 8: 7.29 / 1.38; full model 2.55 / 1.02 — another dataset, for the ordering only."
    - "RecErr, eq. (8.1), on the irregular horse meshes in [-1, 1] after carrying the SR reconstruction back (includes the remeshing error of Table 7.1)."
