# GALLOP elephant (42,321 V): 120 base faces; the level-3 chamfer is weighted by geodesic
# distance (6.8) so that the ears are not fitted to the shoulders (§7.2.2, Fig. 7.13).
defaults:
  - default
  - _self_
name: gallop_elephant
coarsen:
  target_faces: 120
stages:
  chamfer:
    loss: geodesic_chamfer
    t_geod: 0.2        # in [-1, 1] units; ear-to-shoulder geodesics are several times larger
    n_landmarks: 256
