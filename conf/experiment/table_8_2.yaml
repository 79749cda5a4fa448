# @package _global_
# Table 8.2 (§8.2.1): GALLOP, one model per animal for the baselines; one joint model for the
# patch models (patch PCA, the CoSMAs) and the CCLB-AE. The CoSMAs at the thesis setting (150 epochs,
# model.train): ~41 min (spectral) / ~29 min (spatial) per seed on 2 CPU cores with 2 threads (2026-12-20).
defaults:
  - override /dataset: gallop
table:
  name: table_8_2
  thesis_table: "8.2"
  title: "Table 8.2: reconstruction errors on GALLOP"
  datasets: [gallop]
  # the one-model-per-animal models (PCA, FC-AE, the baselines) train one job per animal: two cores
  # train two animals at once, and the tables of one animal (Table 8.8's, the horse baselines') share the runs
  per_connectivity_datasets:
    gallop: [gallop_horse, gallop_camel, gallop_elephant]
  not_run:
    meshconv: [gallop_elephant]  # model.max_vertices = 30,000 (the notes)
  models: [pca, fc_ae, patch_pca, cosma_spatial, cosma_spectral, coma, neural3dmm, subdivnet, meshconv, cclb_ae]
  seeds: [0, 1, 2]
  columns: [horse, camel, elephant]
  notes:
    - "RecErr, eq. (8.1), on the irregular meshes normalized into [-1, 1]; mean ± std over 3 seeds; split 34 train / 14 test frames per animal (§8.2.1)."
    - "FC-AE (not a thesis model): 500 epochs at lr 1e-4. Measured on the horse (benchmarks/bench_fc_ae_convergence.py): lr 1e-3 sits on a plateau near the mean shape (train RecErr 81 at epochs 50-100, test 87.7 after 100 epochs; 41 after 500, 16.6 after 1500), lr 1e-4 leaves it after ~150 epochs (22 at 250, test 5.8 after 500)."
    - "MeshConv: not run on the elephant (model.max_vertices = 30,000; 42,321 vertices), as in the thesis, which could not train it there (> 20 M parameters, out of a 40 GB GPU)."
    - "PCA and FC-AE: one model per animal (§8.1). Patch PCA: ONE model for all three animals — a PCA (hr_p = 10) of the zero-mean level-4 patches of our SR remeshings (conf/remesh/gallop_*), reconstructions carried back to the irregular meshes; its error includes the remeshing error of Table 7.1."
train:  # the FC-AE's settings (models with a thesis setting override them in model.train)
  epochs: 500
  lr: 1.0e-4
  batch_size: 8
tracking:
  log_checkpoint: false  # the FC-AE of the elephant alone is ~130 MB per seed
