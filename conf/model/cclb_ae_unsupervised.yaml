# Unsupervised CCLB-AE (Table 8.8, §8.2.3): the frames' maps to their template are estimated
# (descriptors + ZoomOut) instead of the true identity; the p2p loss compares with Π V and the
# distance-matrix loss (λ_rec = 10, §5.3.4) rectifies faulty maps. RecErr still compares vertex
# by vertex with the true mesh (the authors' evaluation). §8.1: "When using unsupervised p2p maps,
# we weight the reconstruction loss using λ_rec = 10 [...] and apply dropout inside the
# DiffusionNet blocks" — the authors' horse-unsup config: DiffusionNet's dropout=True, p = 0.5.
# (That config also decodes with 8 blocks of internal width 2C and never decays the learning
# rate within 150 epochs; we keep Table 5.2's 4 + 4 blocks and the GALLOP schedule.)
defaults:
  - cclb_ae
  - _self_
name: cclb_ae_unsupervised
maps: unsupervised
lambda_rec: 10.0
dropout: 0.5
