# @package _global_
# Table 8.8 on the GALLOP horse (REDUCED, not the thesis setting): the unsupervised CCLB-AE whose
# frame maps end with the deformation refinement (cclb_ae_unsupervised_deformed_maps) against the
# default maps, three seeds, and the same refinement after the default ZoomOut to k = 100
# (cclb_ae_unsupervised_deformed_k100_maps, no ZoomOut to k = 300); the schedule and optimizer of
# table_8_8_unsupervised_schedule_reduced (the runs are shared with it and with
# table_8_8_fine_maps_reduced: same run hashes).
# `snakemake -c2 table_8_8_deformed_maps_reduced` (~28 min of training per run on a 2-core host,
# ~12 min for the 48 frames' k = 300 maps).
defaults:
  - table_8_8_fine_maps_reduced
  - _self_
table:
  name: table_8_8_deformed_maps_reduced
  title: "Table 8.8, REDUCED: the unsupervised CCLB-AE with deformation-refined frame maps against the default maps, GALLOP horse, 48 epochs, the 150-epoch schedule compressed 3.1x (3 seeds)"
  models: [cclb_ae_unsupervised, cclb_ae_unsupervised_deformed_maps, cclb_ae_unsupervised_deformed_k100_maps]
  seeds: [0, 1, 2]
  notes:
    - "REDUCED: 48 of 150 epochs, lr 1e-3 decayed x0.7 after epochs 18 and 36, Adam beta2 = 0.99, dropout 0.5, L = L1 + 10 L2, seeds 0 to 2, the horse only (otherwise as table_8_8_unsupervised_schedule_reduced)."
    - "Frame maps: descriptors (WKS) -> k_init 30 -> ZoomOut to k_final on farthest-point samples, nearest neighbours in the k_final-dimensional spectral embedding; default 100 on 2,000 samples. Deformed maps: ZoomOut to 300 on 4,000 samples (deformed_maps) or the default 100 on 2,000 (deformed_k100_maps), then one nearest-neighbour step in the spectral embedding joined with the template's positions moved by the map's displacement smoothed in 50 eigenfunctions (weight 1). RecErr, eq. (8.1), vertex by vertex against the true mesh, in [-1, 1]. Per-animal PCA on the horse: 0.069."
