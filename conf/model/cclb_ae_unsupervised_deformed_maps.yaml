# Unsupervised CCLB-AE (Table 8.8) whose frame maps end with the deformation refinement
# (meshae.correspondence.maps.deformation_refined_p2p): after ZoomOut to k = 300 (as
# cclb_ae_unsupervised_fine_maps), one nearest-neighbour step in the spectral embedding joined with
# the positions of the template moved by the map's displacement, smoothed in its first 50
# eigenfunctions. On three test frames of the GALLOP horse the targets Pi V drop from 2.69 to 1.95
# (weights 0.5 / 1 / 2 / 3: 2.27 / 1.95 / 2.04 / 2.20; smoothing in 20 / 50 / 100 eigenfunctions at
# weight 1: 2.33 / 1.95 / 2.43; three iterations at weight 2: 2.42; benchmarks/bench_map_target_floor.py).
defaults:
  - cclb_ae_unsupervised_fine_maps
  - _self_
name: cclb_ae_unsupervised_deformed_maps
frame_map_params:
  deform_k: 50
  deform_weight: 1.0
