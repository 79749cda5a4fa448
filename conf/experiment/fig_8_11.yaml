# @package _global_
# Fig. 8.11 (§8.2.4): ablation of the CoSMAs — w/o surface-aware loss, K = 4 (spectral), 2^3 and
# 2^4 channels, hr_p = 8, against the full models. The thesis runs it on FAUST's "unknown poses"
# (one connectivity, unseen poses), which may not be redistributed; the stand-in here is the
# GALLOP horse (one connectivity, its last 14 poses unseen), remeshed as for Table 8.2. Thesis
# setting: 150 epochs, lr 1e-3 (spatial) / 1e-4 (spectral), one seed as printed (no std);
# on one CPU core ~20 min (spatial) / ~25 min (spectral) per model here.
defaults:
  - override /dataset: gallop_horse
table:
  name: fig_8_11
  thesis_table: "8.11"
  title: "Fig. 8.11: CoSMA ablation (GALLOP horse; thesis: FAUST unknown poses)"
  datasets: [gallop_horse]
  models: [cosma_spatial_no_sa, cosma_spatial_c8, cosma_spatial_hr8, cosma_spatial,
           cosma_spectral_no_sa, cosma_spectral_k4, cosma_spectral_c8, cosma_spectral_hr8, cosma_spectral]
  seeds: [0]
  columns: [horse]
  thesis_columns: {horse: null}
  include_thesis_models: false
  notes:
    - "The thesis's values (FAUST unknown poses, RecErr): spatial / spectral CoSMA w/o surface-aware loss 4.06 / 1.08; K = 4: – / 1.04; 2^3 and 2^4 channels 2.72 / 1.05; hr_p = 8: 7.29 / 1.38; full model 2.55 / 1.02 — another dataset, for the ordering only."
    - "RecErr, eq. (8.1), on the irregular horse meshes in [-1, 1] after carrying the SR reconstruction back (includes the remeshing error of Table 7.1)."
