# @package _global_
# Table 8.8 on the GALLOP camel (REDUCED, not the thesis setting): the unsupervised CCLB-AE with the
# default frame maps (descriptors + ZoomOut to k = 100) and with the deformation refinement after
# that ZoomOut (cclb_ae_unsupervised_deformed_k100_maps, the cheaper of the two refined settings),
# trained on the camel alone as the thesis does, with the horse rows' training: 48 epochs, the
# 150-epoch schedule compressed 3.1x, Adam beta2 = 0.99, dropout 0.5, L = L1 + 10 L2, one seed.
# `snakemake -c2 table_8_8_camel_reduced` (~55 min of training per model on a 2-core host).
defaults:
  - table_8_8_unsupervised_schedule_reduced
  - _self_
table:
  name: table_8_8_camel_reduced
  title: "Table 8.8, REDUCED: unsupervised CCLB-AE, default and deformation-refined frame maps, GALLOP camel, 48 epochs, the 150-epoch schedule compressed 3.1x (1 seed)"
  datasets: [gallop_camel]
  columns: [camel]
  models: [cclb_ae_unsupervised_xyz_maps, cclb_ae_unsupervised]
  seeds: [0]
  notes:
    - "REDUCED: 48 of 150 epochs (34 training frames, one per step), lr 1e-3 decayed x0.7 after epochs 18 and 36 (the thesis's schedule: after 55 and 110); Adam beta2 = 0.99, dropout 0.5, lambda_rec = 10; one seed; the camel only. Test curve in run.json (test_rec_err_history), MLflow (test_rec_err) and figures/loss_curve.png."
    - "Frame maps: descriptors (WKS) -> k_init 30 -> ZoomOut to 100 on 2,000 farthest-point samples; deformed_k100_maps adds one nearest-neighbour step in the spectral embedding joined with the template's positions moved by the map's displacement smoothed in 50 eigenfunctions (weight 1)."
    - "RecErr, eq. (8.1), on the irregular test meshes in [-1, 1], measured vertex by vertex against the true mesh although training saw only the estimated maps. Per-animal PCA on the camel: 0.204."
