# GALLOP elephant (42,321 V): 120 base faces; the level-3 chamfer is weighted by geodesic
# distance (6.8) so that the ears are not fitted to the shoulders (§7.2.2, Fig. 7.13).
defaults:
  - gallop
  - _self_
name: gallop_elephant
coarsen:
  target_faces: 120
stages:
  chamfer:
    # Level 3 runs 1500 steps instead of 500; level 4 OT takes 3000 samples per
    # surface and step (1000 left the ears unresolved), 30 steps at lr 4. Horse, reference-pose
    # template, all 48 frames: RecErr 0.131 -> 0.074 with both changes (3000-point OT with only
    # 500 L3 steps: 0.118); about 4.5 min per remeshing on one CPU thread (sweep of 2026-12-15).
    iterations: 1500
    patience: 300
    loss: geodesic_chamfer
    t_geod: 0.2        # in [-1, 1] units; ear-to-shoulder geodesics are several times larger
    n_landmarks: 256
  ot:
    ot_points: 3000
    iterations: 30
    lr: 4.0
