# Patch PCA (joint, closed form): one PCA with hr_p components for the zero-mean level-4 patches of
# all SR meshes of a collection, shape embedding = concatenated patch codes — the linear
# counterpart of CoSMA (§5.2). hr_p = 10 as CoSMA (Table 5.1).
defaults:
  - patch_pca_schema
  - _self_
name: patch_pca
arch: patch_pca
latent_dim: 10
level: 4
