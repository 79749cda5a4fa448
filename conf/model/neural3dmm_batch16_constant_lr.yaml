# neural3dmm at batch 16 and a constant 1e-3 (the default before 2026-12-25). The control of
# table_8_2_baselines_horse_seeds_reduced that made batch 4 with the authors' decay the default:
# horse, 300 epochs, seeds 0-2, 7.92 ± 0.61 against 3.45 ± 0.15.
defaults:
  - neural3dmm
  - _self_
name: neural3dmm_batch16_constant_lr
train:
  batch_size: 16
  lr_decay: 1.0
