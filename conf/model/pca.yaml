# PCA autoencoder baseline (§3.3), closed form via an SVD, one per connectivity; hr from the dataset.
defaults:
  - pca_schema
  - _self_
name: pca
arch: pca
