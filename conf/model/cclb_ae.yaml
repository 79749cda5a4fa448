# CCLB-AE (§5.3, Table 5.2): DiffusionNet encoder (xyz -> F features per vertex), spectral mesh
# pooling into the k2-dimensional CCLB of the collection (eq. 5.15), unpooling to the template
# (eq. 5.16), template xyz appended, DiffusionNet decoder -> xyz. GALLOP's setting: F = 40,
# k2 = 26 (hr = 1,040), 933,291 parameters. k1 = k2 + 5 (Fig. 2.6; the authors' GALLOP config: 33).
# Thesis / authors' optimizer (DISCO-AE's configs): Adam lr 1e-3 with betas (0.9, 0.99), x0.7 every
# 55 epochs, 150 epochs, one shape per step; true maps within a sequence (supervised),
# unsupervised ones between connectivities. (Until 2026-12-22 our runs used torch's default
# beta2 = 0.999: model cclb_ae_torch_adam.)
defaults:
  - cclb_ae_schema
  - _self_
name: cclb_ae
arch: cclb_ae
latent_dim: 1040  # = k2 * features
features: 40
k2: 26
k1: null  # k2 + 5
k_eig: 128
width: 128
n_blocks: 4
mlp_hidden: [128, 128]
operators: frame
maps: supervised
lambda_rec: 0.0
# Maps between the connectivities' templates: nearest neighbours in the shared pose frame
# (unit area, centred), without ZoomOut. Descriptor maps (WKS, pyFM's energies) refined by ZoomOut
# are near chance between different animals (round trip 0.45 of sqrt(area), horse/camel/elephant
# Fig. 2.6 errors 0.27/0.12/0.18 at k2 = 50 against 0.07/0.07/0.09 this way,
# benchmarks/bench_correspondence.py); ZoomOut assumes near-isometric shapes.
map_params:
  init: extrinsic
  refine: false
frame_map_params: {}  # maps of frames to their template (maps: unsupervised): descriptors + ZoomOut
eval_batch_size: 8
train:
  lr: 1.0e-3
  lr_decay: 0.7
  lr_decay_every: 55
  epochs: 150
  batch_size: 1
  betas: [0.9, 0.99]
