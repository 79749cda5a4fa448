# Unsupervised CCLB-AE (Table 8.8) whose frame maps are the default ones (ZoomOut to k = 100 on
# 2,000 samples) ended with the deformation refinement of cclb_ae_unsupervised_deformed_maps
# (meshae.correspondence.maps.deformation_refined_p2p, 50 eigenfunctions, weight 1) — without that
# model's ZoomOut to k = 300. On the GALLOP horse the maps' targets Pi V lie as close to the true
# meshes (train / test frames 2.98 / 2.39 against 3.05 / 2.40, benchmarks/bench_map_target_floor.py
# --map k_final=100 zoomout_samples=2000 deform_k=50 deform_weight=1.0) at a quarter of the time per
# frame (3 s against 12 s): the refinement for the larger animals, where k = 300 is costly. The
# model at 48 epochs (table_8_8_deformed_maps_reduced) keeps two thirds of the gain: 3.13 / 2.78
# (seeds 0 / 1) against 2.81 / 2.68 after k = 300 and the default maps' 3.28 / 3.34.
defaults:
  - cclb_ae_unsupervised
  - _self_
name: cclb_ae_unsupervised_deformed_k100_maps
frame_map_params:
  deform_k: 50
  deform_weight: 1.0
