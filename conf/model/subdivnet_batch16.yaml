# subdivnet at batch 16 (the default before 2026-12-25): 3 Adam steps per epoch on GALLOP's 34
# training frames per animal. A control of table_8_2_baselines_horse_reduced: horse, 300 epochs,
# seed 0, 18.4 against 11.6 at batch 4; its MSE training loss was still falling at epoch 300.
defaults:
  - subdivnet
  - _self_
name: subdivnet_batch16
train:
  batch_size: 16
