# @package _global_
# Table 9.5 and Fig. 9.5 (§9.2): predict how a crash goes on from its first s steps, in the
# embedding space of a collection model, decode and measure RecErr. BEAMS stands in for TRUCK.
# Built by workflow/rules/timeseries.smk (target `table_9_5`): features per model run (cached),
# predictions per (model, seed), the table and the figure.
defaults:
  - override /dataset: beams_ts
table:
  name: table_9_5
  thesis_table: "9.5"
  title: "Table 9.5 on BEAMS (thesis: TRUCK, CCLB-AE space): time-series prediction in a joint embedding"
  datasets: [beams_ts]
  models: [patch_pca, pca, cosma_spatial, cosma_spectral]  # the CoSMAs at the thesis setting (150 epochs): hours on a CPU
  seeds: [0]
  include_thesis_models: false
  notes:
    - "RecErr, eq. (8.1), per component mesh in [-1, 1], averaged over components, the 22 unseen test simulations and the predicted steps s+1..e (e = 29); 'to true' = eq. (9.10), 'to reconstruction' = eq. (9.11)."
    - "Joint: one predictor for all units of all six components in the common space — for a patch model the patch space (per patch its code hr_p = 10 and its centre); separate: one predictor per component. PCA (one space per component) runs separate predictors only."
    - "Parameters chosen on the training simulations only (3 of 10 held out), by the squared error of the predicted states; the thesis column is TRUCK in the CCLB-AE space, only indicative for BEAMS."
    - "r_DMD is the searched value; a rank above the observables' dimension is the full rank (patch models: 13 values per patch, so r_DMD = 80 at d = 5 fits rank 65; runs since the search clips ranks print the fitted one)."
timeseries:
  n_steps: 29
  inputs: [10, 12]
