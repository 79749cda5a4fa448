# GALLOP camel (21,887 V, 26 non-manifold and 5 boundary edges): 100 base faces (authors: 100).
# Not the shared GALLOP settings (conf/remesh/gallop.yaml), measured through the whole pipeline
# (Table 7.1 protocol, all 48 frames; RecErr, Hausdorff x |V|; issue 11, 2026-12-18):
#   these settings (area samples, no polish)              0.1145, 316
#   vertex-weighted level 3 (ir_samples: vertices)         0.116,  581
#   vertex-weighted level 3 + level-4 polish (gallop.yaml) 0.205,  525
# The polish halves the template's own error (sum of squared input-vertex distances 0.254 ->
# 0.134), yet the frames' error rises, at the hind legs and the tail. The camel's irregular
# frames are derived from the authors' SR frames (SOURCES.md 1d): every vertex follows its
# authors' SR face affinely, so the template predicts the frames' error worse than on the
# horse and the elephant, whose frames are the originals. Control on the horse (frames
# 0,4,..,44): horse frames derived the same way from the authors' horse SR frames turn the
# polish from a gain into a loss as on the camel (original frames 0.0348 -> 0.0325 with the
# polish; derived frames 0.0525 -> 0.0563).
defaults:
  - default
  - _self_
name: gallop_camel
coarsen:
  target_faces: 100
stages:
  chamfer:
    # Fig. 7.10's lighter chamfer regularization (w_E=0.1, w_L=0.01, w_N=0.001) instead of (1, 0.1, 0.001)
    w_edge: 0.1
    w_laplacian: 0.01
