# neural3dmm at its authors' batch 16 (with their lr x 0.99 per epoch): 3 Adam steps per epoch on
# GALLOP's 34 training frames per animal. A control of table_8_2_baselines_horse_reduced: horse, 300
# epochs, seed 0, 5.33 against the default's 3.43 at batch 4.
defaults:
  - neural3dmm
  - _self_
name: neural3dmm_batch16
train:
  batch_size: 16
