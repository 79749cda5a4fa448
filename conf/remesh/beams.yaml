# BEAMS components (open thin-walled parts, 500-3,000 V): 15-20 base faces and the boundary
# loss (6.9) so that the SR boundary follows the irregular one (§7.2.2, Fig. 7.12).
defaults:
  - default
  - _self_
name: beams
coarsen:
  target_faces: 18
stages:
  chamfer:
    w_boundary: 1.0
    n_boundary_samples: 1000
  ot:
    w_boundary: 1.0
    n_boundary_samples: 1000
