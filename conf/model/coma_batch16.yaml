# coma at the paper's batch 16 (the default before 2026-12-25): 3 Adam steps per epoch on GALLOP's 34
# training frames per animal, 900 in 300 epochs. The control of table_8_2_baselines_horse_reduced that
# made batch 4 the default: horse, 300 epochs, seeds 0-2, 6.87 ± 0.56 against 4.12 ± 0.42.
defaults:
  - coma
  - _self_
name: coma_batch16
train:
  batch_size: 16
