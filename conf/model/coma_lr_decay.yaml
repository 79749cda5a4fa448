# coma with the Neural3DMM authors' learning-rate decay (x 0.99 after every epoch, from 1e-3), which
# took Neural3DMM on the horse from 6.99 to 3.43 at batch 4 (table_8_2_baselines_horse_reduced). Not
# for CoMA: 4.72 against 4.24 at a constant rate (seed 0). The CoMA paper's own schedule starts at
# 8e-3 (12.4 here, conf/model/coma.yaml).
defaults:
  - coma
  - _self_
name: coma_lr_decay
train:
  lr_decay: 0.99
  lr_decay_every: 1
