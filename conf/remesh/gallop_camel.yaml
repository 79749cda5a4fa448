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
