# Shared by the GALLOP animals (conf/remesh/gallop_<animal>.yaml inherit it): the default pipeline
# with vertex-weighted chamfer fits and a level-4 polish after OT (issue 11, part 5).
defaults:
  - default
  - _self_
name: gallop
stages:
  chamfer:
    # Fig. 7.10's lighter chamfer regularization (w_E=0.1, w_L=0.01, w_N=0.001) instead of
    # (1, 0.1, 0.001): with w_E=1 the edge-length "membrane" keeps the level-3 mesh out of the
    # ears and hooves; on the horse (frames 0,4,..,44, level-4 stage off) the remeshing error
    # drops from 0.285 to 0.145 and Hausdorff x |V| from 297 to 207 (sweep of 2026-12-15).
    w_edge: 0.1
    w_laplacian: 0.01
    # The IR -> SR chamfer sum over the irregular vertices instead of area samples: Table 7.1's
    # error sums over vertices, and half of the horse's error sat in ~160 vertices of the ears
    # (dense vertices, little area) that area samples rarely hit. Reference pose, frames 0,4,..,44,
    # level 3 only (sweep of 2026-12-18, /tmp scripts, numbers in issue 11's note): horse
    # 0.090 -> 0.034, camel 0.145 -> 0.114, elephant (geodesic chamfer) 0.672 (Table 7.1 before) -> 0.340.
    ir_samples: vertices
  polish:
    # A second level-4 stage after OT: the vertex-weighted chamfer with light regularization.
    # The stage guard undoes it on a part where it ends farther from the input.
    level: 4
    loss: chamfer
    iterations: 500
    lr: 1.0
    momentum: 0.9
    n_samples: 8000
    ir_samples: vertices
    w_edge: 0.01
    w_laplacian: 0.01
    w_normal: 0.001
    w_boundary: 0.0
    patience: 150
    torch_threads: 1
    device: cpu
