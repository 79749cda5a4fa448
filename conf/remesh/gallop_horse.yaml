# GALLOP horse (8,431 V): 115 base faces, as the original authors' base mesh (SOURCES.md 1c).
defaults:
  - gallop
  - _self_
name: gallop_horse
coarsen:
  target_faces: 115
stages:
  chamfer:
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
