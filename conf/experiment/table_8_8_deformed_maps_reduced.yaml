# @package _global_
# Table 8.8 on the GALLOP horse (REDUCED, not the thesis setting): the unsupervised CCLB-AE whose
# frame maps end with the deformation refinement (cclb_ae_unsupervised_deformed_maps) against the
# default maps, three seeds; the schedule and optimizer of table_8_8_unsupervised_schedule_reduced
# (the runs are shared with it and with table_8_8_fine_maps_reduced: same run hashes).
# `snakemake -c2 table_8_8_deformed_maps_reduced` (~28 min of training per run on a 2-core host,
# ~12 min for the 48 frames' k = 300 maps).
defaults:
  - table_8_8_fine_maps_reduced
  - _self_
table:
  name: table_8_8_deformed_maps_reduced
  title: "Table 8.8, REDUCED: the unsupervised CCLB-AE with deformation-refined frame maps against the default maps, GALLOP horse, 48 epochs, the 150-epoch schedule compressed 3.1x (3 seeds)"
  models: [cclb_ae_unsupervised, cclb_ae_unsupervised_deformed_maps]
  seeds: [0, 1, 2]
