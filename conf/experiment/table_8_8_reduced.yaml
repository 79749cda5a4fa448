# @package _global_
# REDUCED setting of Table 8.8 (not the thesis setting): the unsupervised CCLB-AE against the
# global-pooling baseline on the GALLOP horse only, 15 of 150 epochs, one seed (lr 1e-3 constant).
# Camel and elephant are left out here (~40 min and ~2 h per model at this length on 2 CPU cores);
# the thesis setting is `snakemake -c2 table_8_8`. The unsupervised CCLB-AE run is the one of
# table_8_9_reduced (same configuration, so the same run folder).
defaults:
  - table_8_8
  - _self_
model:
  train:
    epochs: 15
table:
  name: table_8_8_reduced
  title: "Table 8.8, unsupervised CCLB-AE and global pooling in a REDUCED setting (15 of 150 epochs, 1 seed, GALLOP horse only)"
  datasets: [gallop_horse]
  seeds: [0]
  columns: [horse]
  notes:
    - "REDUCED: 15 of the thesis's 150 epochs, one seed, the horse only; loss curves in MLflow experiment table_8_8_reduced."
    - "RecErr, eq. (8.1), on the irregular test meshes in [-1, 1], measured vertex by vertex against the true mesh although training saw only the estimated maps. Per-animal PCA on the horse: 0.069."
    - "Global pooling: k1 = k2 = 1, F = 1,040 (Lemma 1: the area-weighted feature mean, duplicated on the template)."
