# @package _global_
# REDUCED setting of Table 8.9 (not the thesis setting): the CCLB-AE ablation on the GALLOP horse
# at 15 of 150 epochs, one seed (lr 1e-3 constant: the first decay comes after epoch 55). It checks
# the ordering of the four variants early in training; the thesis setting is `snakemake -c2 table_8_9`.
defaults:
  - table_8_9
  - _self_
model:
  train:
    epochs: 15
table:
  name: table_8_9_reduced
  title: "Table 8.9, CCLB-AE ablation in a REDUCED setting (15 of 150 epochs, 1 seed; GALLOP horse, thesis: FAUST)"
  notes:
    - "REDUCED: 15 of the thesis's 150 epochs, one seed; loss curves in MLflow experiment table_8_9_reduced."
    - "The thesis's values (FAUST unknown individuals, 150 epochs): w/o spectral pooling 19.6, w/o reconstruction loss 4.7, with unsupervised maps 2.3, with supervised maps 0.7 — another dataset, for the ordering only. Per-animal PCA on the horse: 0.069."
