# neural3dmm_batch4 with its authors' learning-rate decay (x 0.99 after every epoch: 1e-3 falls to 4.9e-5 by
# epoch 300), the one setting of the Neural3DMM code that the default leaves out. A control of
# table_8_2_baselines_horse_reduced: is Neural3DMM's stalled fit (train RecErr 6.6-6.7 at batch
# 16 and 4, L1 loss ~8.5e-3) the noise of a constant rate?
defaults:
  - neural3dmm_batch4
  - _self_
name: neural3dmm_batch4_lr_decay
train:
  lr_decay: 0.99
  lr_decay_every: 1
