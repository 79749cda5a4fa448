# @package _global_
# Table 8.8 on the GALLOP camel (REDUCED, not the thesis setting): the unsupervised CCLB-AE with
# frame maps that see the vertex coordinates, their ZoomOut run template -> frame
# (cclb_ae_unsupervised_xyz_reverse_maps: mean geodesic error 0.018 over the 48 frames, model 12.3
# at seed 0) or frame -> template (cclb_ae_unsupervised_xyz_maps: 0.030, model 32.6), and with the
# default maps (they swap the camel's legs: 0.151; model 256 at seed 0), and, as a control, the same
# training with the true maps (cclb_ae_unsupervised_true_maps: 3.89 at seed 0, the thesis's unsupervised
# model 3.3), trained on the camel alone as the thesis does,
# with the horse rows' training:
# 48 epochs, the 150-epoch schedule compressed 3.1x, Adam beta2 = 0.99, dropout 0.5,
# L = L1 + 10 L2, one seed.
# `snakemake -c2 table_8_8_camel_reduced` (~80 min of training per model at 90-105 s per epoch on
# a 2-core host, ~8 min for the 48 frames' maps).
defaults:
  - table_8_8_unsupervised_schedule_reduced
  - _self_
table:
  name: table_8_8_camel_reduced
  title: "Table 8.8, REDUCED: unsupervised CCLB-AE, coordinate-aware frame maps (ZoomOut reversed / forward) and default maps, GALLOP camel, 48 epochs, the 150-epoch schedule compressed 3.1x (1 seed)"
  datasets: [gallop_camel]
  columns: [camel]
  models: [cclb_ae_unsupervised_xyz_reverse_maps, cclb_ae_unsupervised_xyz_maps, cclb_ae_unsupervised, cclb_ae_unsupervised_true_maps]
  seeds: [0]
  notes:
    - "REDUCED: 48 of 150 epochs (34 training frames, one per step), lr 1e-3 decayed x0.7 after epochs 18 and 36 (the thesis's schedule: after 55 and 110); Adam beta2 = 0.99, dropout 0.5, lambda_rec = 10; one seed; the camel only. Test curve in run.json (test_rec_err_history), MLflow (test_rec_err) and figures/loss_curve.png."
    - "Frame maps: descriptors (WKS, 20 columns) -> k_init 30 -> ZoomOut to 100 on 2,000 farthest-point samples; xyz_maps appends the unit-area, centred vertex coordinates five times to the descriptors (xyz_descriptors: 5); xyz_reverse_maps also runs the ZoomOut of the frame -> template map from the template to the frame and transposes it back (reverse_zoomout)."
    - "RecErr, eq. (8.1), on the irregular test meshes in [-1, 1], measured vertex by vertex against the true mesh although training saw only the estimated maps. Per-animal PCA on the camel: 0.204."
