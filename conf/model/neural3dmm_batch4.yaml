# neural3dmm with batch 4 instead of the paper's 16: GALLOP has 34 training frames per animal, so batch
# 16 gives 3 Adam steps per epoch (900 in 300 epochs) where the paper, on tens of thousands of meshes, took over
# a thousand per epoch; batch 4 gives 9 (2,700). A control of table_8_2_baselines_horse_reduced:
# does the baselines' gap to the thesis come from too few optimizer steps?
defaults:
  - neural3dmm
  - _self_
name: neural3dmm_batch4
train:
  batch_size: 4
