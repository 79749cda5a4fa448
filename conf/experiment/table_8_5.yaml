# @package _global_
# Table 8.5 (§8.2.1): SYN, errors x100; hr = 10.
defaults:
  - syn
  - _self_
table:
  name: table_8_5
  title: "Table 8.5: reconstruction errors (x100) on SYN"
  models: [pca, fc_ae, patch_pca, coma_syn, cosma_spatial, cosma_spectral]
  notes:
    - "RecErr, eq. (8.1): sum over the 153 vertices of squared distances, meshes in [-1, 1]; printed x100 like Table 8.5; mean ± std over 3 seeds."
    - "PCA, FC-AE, patch PCA: the main job's SYN runs (same settings). CoSMA: the thesis's optimizer settings (model.train: 150 epochs, lr 1e-3 spatial / 1e-4 spectral), surface-aware loss, a random 0/120/240 rotation per patch and step (the thesis adds all three rotations of every patch, 3x the data per epoch)."
    - "SYN is one level-4 patch: hr = hr_p = 10 for the CoSMAs and the patch PCA, as in the thesis."
