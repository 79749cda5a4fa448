# @package _global_
# REDUCED setting of Fig. 8.13 (not the thesis setting): the k2 sweep of the CCLB-AE (hr = k2 · F =
# 1,040 fixed, k2 = 1 is global pooling) at its eight points (k2 = 1, 5, 10, 20, 26, 40, 52, 65)
# on the GALLOP horse alone, 6 of 100 epochs, one seed, true maps within the
# sequence (~85 s per horse epoch on the slow 2-core host of 2026-12-22). With one connectivity
# the CCLB spans the template's first k2 eigenfunctions, so this checks the k2 / F balance of
# spectral pooling, not the consistency of the basis across animals. Thesis setting:
# `snakemake -c2 fig_8_13` (three animals, 100 epochs).
defaults:
  - fig_8_13
  - _self_
model:
  train:
    epochs: 6
    # torch's default Adam, with which these runs were made (2026-12-21/22), before the CCLB-AE
    # configs took the authors' beta2 = 0.99; kept so that the measured runs stay this table's.
    betas: [0.9, 0.999]
table:
  name: fig_8_13_reduced
  title: "Fig. 8.13 in a REDUCED setting: RecErr on the GALLOP horse against k2 (hr = k2 · F = 1,040; 6 of 100 epochs, 1 seed)"
  datasets: [gallop_horse]
  models: [cclb_k2_1, cclb_k2_5, cclb_k2_10, cclb_k2_20, cclb_k2_26, cclb_k2_40, cclb_k2_52, cclb_k2_65]
  seeds: [0]
  columns: [horse]
  notes:
    - "REDUCED: 6 of the thesis's 100 epochs, one seed, the horse only, the thesis's eight points k2 = 1 / 5 / 10 / 20 / 26 / 40 / 52 / 65; loss curves in MLflow experiment fig_8_13_reduced."
    - "The thesis plots its sweep (three animals, 100 epochs) without printed values; its message: k2 and F must be balanced, both ends (k2 = 1, and small F) degrade. Per-animal PCA on the horse: 0.069."
