# @package _global_
# Table 8.8 on the GALLOP elephant (REDUCED, not the thesis setting): the unsupervised CCLB-AE
# with the camel's coordinate-aware frame maps whose ZoomOut runs template -> frame
# (cclb_ae_unsupervised_xyz_reverse_maps) and with the default maps (cclb_ae_unsupervised),
# trained on the elephant alone as the thesis does, with the horse rows' training: 48 epochs, the
# 150-epoch schedule compressed 3.1x, Adam beta2 = 0.99, dropout 0.5, L = L1 + 10 L2, one seed.
# The frames' maps and their geodesic errors first (the cclb_maps stage; its maps.json):
# `snakemake -c2 results/cclb/gallop_elephant/<model>/<context>/maps.json` (the path:
# `snakemake -n table_8_8_elephant_reduced`). Training: `snakemake -c2 table_8_8_elephant_reduced`
# (the elephant has 42,321 vertices, ~2x the camel: ~3-4 h per model on a 2-core host).
# The xyz_reverse maps of its first 20 frames (a one-off probe, 2026-12-24): 0.0128 mean geodesic
# error (max 0.0189), 28 s per map; all 48 frames (the cclb_maps report): 0.0122 (max 0.0189).
defaults:
  - table_8_8_unsupervised_schedule_reduced
  - _self_
table:
  name: table_8_8_elephant_reduced
  title: "Table 8.8, REDUCED: unsupervised CCLB-AE, coordinate-aware frame maps (ZoomOut reversed) and default maps, GALLOP elephant, 48 epochs, the 150-epoch schedule compressed 3.1x (1 seed)"
  datasets: [gallop_elephant]
  columns: [elephant]
  models: [cclb_ae_unsupervised_xyz_reverse_maps, cclb_ae_unsupervised]
  seeds: [0]
  notes:
    - "REDUCED: 48 of 150 epochs (34 training frames, one per step), lr 1e-3 decayed x0.7 after epochs 18 and 36 (the thesis's schedule: after 55 and 110); Adam beta2 = 0.99, dropout 0.5, lambda_rec = 10; one seed; the elephant only. Test curve in run.json (test_rec_err_history), MLflow (test_rec_err) and figures/loss_curve.png."
    - "Frame maps: descriptors (WKS, 20 columns) -> k_init 30 -> ZoomOut to 100 on 2,000 farthest-point samples; xyz_reverse_maps appends the unit-area, centred vertex coordinates five times to the descriptors and runs the ZoomOut of the frame -> template map from the template to the frame, transposed back."
    - "RecErr, eq. (8.1), on the irregular test meshes in [-1, 1], measured vertex by vertex against the true mesh although training saw only the estimated maps. Per-animal PCA on the elephant: 1.22; thesis: unsupervised CCLB-AE 11.5 +- 0.4, global pooling 50.2 +- 9.7."
