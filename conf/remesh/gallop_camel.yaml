# GALLOP camel (21,887 V, 26 non-manifold and 5 boundary edges): 100 base faces (authors: 100).
defaults:
  - gallop
  - _self_
name: gallop_camel
coarsen:
  target_faces: 100
