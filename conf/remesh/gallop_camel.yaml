# GALLOP camel (21,887 V, 26 non-manifold and 5 boundary edges): 100 base faces (authors: 100).
defaults:
  - default
  - _self_
name: gallop_camel
coarsen:
  target_faces: 100
stages:
  chamfer:
    # Fig. 7.10's lighter chamfer regularization (w_E=0.1, w_L=0.01, w_N=0.001) instead of
    # (1, 0.1, 0.001): with w_E=1 the edge-length "membrane" keeps the level-3 mesh out of the
    # ears and hooves; on the horse (frames 0,4,..,44, level-4 stage off) the remeshing error
    # drops from 0.285 to 0.145 and Hausdorff x |V| from 297 to 207 (sweep of 2026-12-15).
    w_edge: 0.1
    w_laplacian: 0.01
    # Level 3 runs 1500 steps instead of 500; level 4 OT takes 3000 samples per
    # surface and step (1000 left the ears unresolved), 30 steps at lr 4. Horse, reference-pose
    # template, all 48 frames: RecErr 0.131 -> 0.074 with both changes (3000-point OT with only
    # 500 L3 steps: 0.118); about 4.5 min per remeshing on one CPU thread (sweep of 2026-12-15).
    iterations: 1500
    patience: 300
  ot:
    ot_points: 3000
    iterations: 30
    lr: 4.0
