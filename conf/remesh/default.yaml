# Semi-regular remeshing pipeline (§7.2): coarsen -> level 3 chamfer fit -> level 4 OT fit -> project.
# Read by meshae.remesh.pipeline.RemeshConfig.from_mapping (unknown keys are errors).
# Weights of Fig. 7.10: chamfer stage w_E=1, w_L=0.1, w_N=0.001; OT stage w_E=1e-4, w_L=0.01, w_N=0.001.
# Lengths (t_geod, blur) are in the [-1, 1] coordinates the pipeline fits in (normalize: true).
name: default
normalize: true
project: true
pool_size: 200000   # irregular surface samples drawn once; each step takes a random subset
seed: 0
start_level: 3
coarsen:            # §6.1, meshae.remesh.coarsen.coarsen
  target_faces: 115           # k*
  edge_weight: 0.0            # λ_E of (6.2)
  area_weight: 0.0            # λ_F of (6.3)
  manifold_guard_faces: null  # k_nm (null: the coarsener's default, 10 k*)
  preserve_boundary: true
stages:
  chamfer:          # (i) level 3, regularized chamfer distance (6.5)-(6.7)
    level: 3
    loss: chamfer
    iterations: 500
    lr: 1.0
    momentum: 0.9
    n_samples: 5000
    w_edge: 1.0
    w_laplacian: 0.1
    w_normal: 0.001
    w_boundary: 0.0
    patience: 150
    torch_threads: 1
    device: cpu
  ot:               # (ii) level 4, regularized debiased Sinkhorn OT
    level: 4
    loss: ot
    iterations: 60
    lr: 1.0
    momentum: 0.9
    ot_points: 1000   # resampled per step and surface (tensorized geomloss without KeOps)
    ot_blur: 0.01
    ot_scaling: 0.5
    w_edge: 0.0001
    w_laplacian: 0.01
    w_normal: 0.001
    w_boundary: 0.0
    patience: 150
    torch_threads: 1
    device: cpu
