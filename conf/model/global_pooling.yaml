# Global-pooling baseline of Table 8.8 (§8.2.3): the CCLB-AE with k1 = k2 = 1, i.e. the
# encoder's features averaged (area-weighted, Lemma 1) over the mesh and duplicated onto the
# template. hr = F = 1,040 on GALLOP (Fig. 8.13's k2 = 1 point). With its unsupervised maps it
# trains as the unsupervised CCLB-AE it is compared with (§8.1: "When using unsupervised p2p maps,
# we weight the reconstruction loss using λ_rec = 10 [...] and apply dropout inside the
# DiffusionNet blocks"): λ_rec = 10, dropout 0.5.
defaults:
  - cclb_ae
  - _self_
name: global_pooling
latent_dim: 1040
features: 1040
k2: 1
k1: 1
maps: unsupervised  # Table 8.8's baseline: unsupervised maps (Table 8.9's 'w/o spectral pooling' uses true ones)
lambda_rec: 10.0
dropout: 0.5
