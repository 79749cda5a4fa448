# Unsupervised CCLB-AE (Table 8.8) with finer frame maps: ZoomOut to k_final = 300 eigenpairs on
# 4,000 farthest-point samples per mesh (the default: 100 on 2,000). Everything else is
# cclb_ae_unsupervised's. On the GALLOP horse the maps' training targets Pi V lie 21 / 26 % closer
# to the true meshes (train / test frames: 3.98 / 3.49 against 5.03 / 4.70,
# benchmarks/bench_map_target_floor.py): the final nearest-neighbour search in the 300-dimensional
# spectral embedding resolves what the 100-dimensional one cannot (the TRUE functional map recovers
# 2.50 at k = 100, 0.27 at k = 300). The model gains little from it at 48 epochs (README, Table 8.8).
defaults:
  - cclb_ae_unsupervised
  - _self_
name: cclb_ae_unsupervised_fine_maps
frame_map_params:
  k_final: 300
  zoomout_samples: 4000
