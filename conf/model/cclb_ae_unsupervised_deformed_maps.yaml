# Unsupervised CCLB-AE (Table 8.8) whose frame maps end with the deformation refinement
# (meshae.correspondence.maps.deformation_refined_p2p): after ZoomOut to k = 300 (as
# cclb_ae_unsupervised_fine_maps), one nearest-neighbour step in the spectral embedding joined with
# the positions of the template moved by the map's displacement, smoothed in its first 50
# eigenfunctions. On three test frames of the GALLOP horse the targets Pi V drop from 2.69 to 1.95
# (weights 0.5 / 1 / 2 / 3: 2.27 / 1.95 / 2.04 / 2.20; smoothing in 20 / 50 / 100 eigenfunctions at
# weight 1: 2.33 / 1.95 / 2.43; three iterations at weight 2: 2.42; benchmarks/bench_map_target_floor.py).
# All frames (train / test): 3.05 / 2.40 against ZoomOut-to-300's 3.98 / 3.49. The model at 48
# epochs (table_8_8_deformed_maps_reduced): 2.81 / 2.68 / 2.42 (seeds 0 / 1 / 2) against the default
# maps' 3.28 / 3.34 / 3.28 (means 2.64 against 3.30); at the thesis's 150 epochs (seed 0,
# table_8_8_horse_thesis_setting) 2.62 against 3.22. After ZoomOut to k = 100 the refinement does as
# well on the targets (2.98 / 2.39, a quarter of the time per frame), the model less well
# (cclb_ae_unsupervised_deformed_k100_maps: 3.13 / 2.78, seeds 0 / 1).
defaults:
  - cclb_ae_unsupervised_fine_maps
  - _self_
name: cclb_ae_unsupervised_deformed_maps
frame_map_params:
  deform_k: 50
  deform_weight: 1.0
