# GALLOP horse (8,431 V): 115 base faces, as the original authors' base mesh (SOURCES.md 1c).
defaults:
  - default
  - _self_
name: gallop_horse
coarsen:
  target_faces: 115
