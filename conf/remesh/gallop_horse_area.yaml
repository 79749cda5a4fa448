# GALLOP horse with the area-sampled fits of 2026-12-15 (no vertex weighting, no polish): a worse
# Table 7.1 fit than conf/remesh/gallop_horse.yaml, but SR patches a joint linear patch model
# reconstructs better (measured 2026-12-18, issue 11 note; same code, results in /tmp):
#                          Table 7.1 (RecErr, Hausdorff x |V|)   patch PCA, Table 8.2 (horse / camel / elephant)
#   gallop_horse.yaml      0.0331, 136                            1.79 / 4.86 / 27.9 (with gallop_elephant.yaml)
#   this file              0.0797, 178                            1.00 / 4.86 / 20.1 (with gallop_elephant_area.yaml)
# Use it for the SR collections by naming it in conf/experiment/table_7_1.yaml (remesh.table.gallop.horse).
defaults:
  - default
  - _self_
name: gallop_horse_area
coarsen:
  target_faces: 115
stages:
  chamfer:
    w_edge: 0.1
    w_laplacian: 0.01
    iterations: 1500
    patience: 300
  ot:
    ot_points: 3000
    iterations: 30
    lr: 4.0
