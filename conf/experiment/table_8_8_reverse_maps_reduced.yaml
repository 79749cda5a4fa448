# @package _global_
# Table 8.8 on the GALLOP horse (REDUCED, not the thesis setting): the unsupervised CCLB-AE whose
# frame maps run their ZoomOut template -> frame (cclb_ae_unsupervised_reverse_maps) against the
# default maps, with the schedule and optimizer of table_8_8_deformed_maps_reduced (its default
# model's seed-1 run is shared: same run hash). One seed (1: the default model's seed-1 run is on disk).
# `snakemake -c2 table_8_8_reverse_maps_reduced` (~28 min of training per run on a 2-core host,
# ~5 min for the 48 frames' maps).
defaults:
  - table_8_8_deformed_maps_reduced
  - _self_
table:
  name: table_8_8_reverse_maps_reduced
  title: "Table 8.8, REDUCED: the unsupervised CCLB-AE with reversed-ZoomOut frame maps against the default maps, GALLOP horse, 48 epochs, the 150-epoch schedule compressed 3.1x (1 seed)"
  models: [cclb_ae_unsupervised_reverse_maps, cclb_ae_unsupervised]
  seeds: [1]
  notes:
    - "REDUCED: 48 of 150 epochs, lr 1e-3 decayed x0.7 after epochs 18 and 36, Adam beta2 = 0.99, dropout 0.5, L = L1 + 10 L2, seed 1, the horse only (otherwise as table_8_8_unsupervised_schedule_reduced)."
    - "Frame maps: descriptors (WKS) -> k_init 30 -> ZoomOut to 100 on 2,000 farthest-point samples; reverse_maps runs the ZoomOut from the template to the frame, started from the transposed initial map, and transposes the result back. RecErr, eq. (8.1), vertex by vertex against the true mesh, in [-1, 1]. Per-animal PCA on the horse: 0.069."
