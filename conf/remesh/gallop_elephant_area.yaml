# GALLOP elephant with the area-sampled fits of 2026-12-15 (no vertex weighting, no polish); see
# conf/remesh/gallop_horse_area.yaml for the trade-off. Table 7.1: 0.699, 2229 (gallop_elephant.yaml:
# 0.211, 956); patch PCA on the elephant 20.1 (gallop_elephant.yaml: 27.9).
defaults:
  - default
  - _self_
name: gallop_elephant_area
coarsen:
  target_faces: 120
stages:
  chamfer:
    w_edge: 0.1
    w_laplacian: 0.01
    iterations: 1500
    patience: 300
    loss: geodesic_chamfer
    t_geod: 0.2        # in [-1, 1] units; ear-to-shoulder geodesics are several times larger
    n_landmarks: 256
  ot:
    ot_points: 3000
    iterations: 30
    lr: 4.0
