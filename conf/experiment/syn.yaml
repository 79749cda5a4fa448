# @package _global_
# Main job, SYN: PCA, the FC-AE and the patch PCA on SYN (§7.1.4), 3 seeds; numbers x100 as in Table 8.5.
# Same runs as table_8_5 (identical train settings: one run, two tables).
defaults:
  - override /dataset: syn
table:
  name: syn
  thesis_table: "8.5"
  title: "SYN reconstruction error (x100), main job"
  datasets: [syn]
  models: [pca, fc_ae, patch_pca]
  seeds: [0, 1, 2]
  scale: 100
  thesis_columns: {syn: syn}
  notes:
    - "RecErr, eq. (8.1): sum over the 153 vertices of squared distances, meshes in [-1, 1]; printed x100 like Table 8.5."
    - "mean ± std over seeds of the mean test-set RecErr; thesis column: Table 8.5 (§8.2.1)."
    - "Patch PCA: SYN is one level-4 patch, so it is the whole-mesh PCA of the patch centred to zero mean (hr_p = 10, not the dataset's hr) — a joint-model check, not a new result on SYN."
train:
  epochs: 200
  batch_size: 16
