# Semi-regular remeshing pipeline (§7.2): coarsen -> level 3 chamfer fit -> level 4 OT fit -> project.
# Read by meshae.remesh.pipeline.RemeshConfig.from_mapping (unknown keys are errors). This file is
# the source of truth for the code defaults: RemeshConfig() equals it (pipeline.DEFAULT_STAGES;
# tests/remesh/test_remesh_tool.py checks that they agree), so change both together.
# Weights: chamfer stage Fig. 7.10's lighter w_E=0.1, w_L=0.01, w_N=0.001 (see below); OT stage
# Fig. 7.10's w_E=1e-4, w_L=0.01, w_N=0.001.
# Lengths (t_geod, blur) are in the [-1, 1] coordinates the pipeline fits in (normalize: true).
name: default
normalize: true
project: true
pool_size: 200000   # irregular surface samples drawn once; each step takes a random subset
seed: 0
# After the final projection (each SR vertex onto its own part), zero-area SR faces and NaN normals
# are "repair"ed (their vertices smoothed tangentially and re-projected) or make the remeshing
# "fail"; either way with a message.
degenerate: repair
# Per part, keep the plain subdivision of the base mesh (projected alike) where the fitted SR mesh
# ends farther from the input (sum of squared input-vertex distances), with a warning: the default
# never does worse than no fitting (issue 11).
unfitted_guard: true
# Per part, undo a fitting stage after the first where its result (projected) lies farther from the
# input than the stage's start: a later stage (OT, a polish) never makes the template worse.
stage_guard: true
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
    # w_E=0.1, w_L=0.01 instead of Fig. 7.10's (1, 0.1): the stiffer edge-length "membrane" shrinks
    # open parts away from their boundaries and thin closed parts onto their mid-planes. RecErr
    # (Table 7.1 protocol, template) of the fit alone (unfitted guard off) vs no fitting, on the test
    # shapes of tests/remesh/test_remesh_tool.py (run as a script; `measure` there), issue 11:
    #   shape (parts)          w_E=1, w_L=0.1   w_E=0.1, w_L=0.01   no fitting
    #   open_parts (7 open)    0.986            0.0598              7.9e-05
    #   torus (genus 1)        0.00127          0.00131             0.0019
    #   thin_boxes (8 closed)  4.90             0.243               ~1e-29 (base mesh exact)
    #   thin_shells (6 closed) 2.93             0.340               0.723
    # On open_parts and thin_boxes the base mesh already lies on the surface and no weights make the
    # fit beat it; unfitted_guard keeps the unfitted parts there (the final SR mesh equals no fitting).
    # Open parts: the boundary loss (w_B=1 here, as conf/remesh/beams.yaml has) brings open_parts' fit to
    # 0.00076 (measured with a 1-step OT stage), still above no fitting.
    w_edge: 0.1
    w_laplacian: 0.01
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
