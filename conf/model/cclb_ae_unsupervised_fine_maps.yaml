# Unsupervised CCLB-AE (Table 8.8) with finer frame maps: ZoomOut to k_final = 300 eigenpairs on
# 4,000 farthest-point samples per mesh (the default: 100 on 2,000). Everything else is
# cclb_ae_unsupervised's. On the GALLOP horse the maps' training targets Pi V lie 37 % closer to
# the true meshes (benchmarks/bench_map_target_floor.py --map k_final=300 zoomout_samples=4000);
# the final nearest-neighbour search in the 300-dimensional spectral embedding resolves what the
# 100-dimensional one cannot (even the TRUE functional map at k = 100 recovers only 2.3, at 120 1.95).
defaults:
  - cclb_ae_unsupervised
  - _self_
name: cclb_ae_unsupervised_fine_maps
frame_map_params:
  k_final: 300
  zoomout_samples: 4000
