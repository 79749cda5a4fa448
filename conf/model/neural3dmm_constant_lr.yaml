# neural3dmm at a constant learning rate (no x 0.99 per epoch), batch 4. A control of
# table_8_2_baselines_horse_reduced: at a constant 1e-3 with the L1 loss its fit stalls (train RecErr
# 6.68, training loss ~8.5e-3); horse, 300 epochs, seed 0: 6.99 against the default's 3.43.
defaults:
  - neural3dmm
  - _self_
name: neural3dmm_constant_lr
train:
  lr_decay: 1.0
