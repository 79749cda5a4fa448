# @package _global_
# Tiny end-to-end check (tests, CI): a 36-shape SYN, PCA and a 2-epoch FC-AE, one seed.
#   snakemake -c2 smoke --config results=/tmp/meshae-smoke
defaults:
  - override /dataset: syn_tiny
  - override /train: fast
table:
  name: smoke
  thesis_table: "8.5"
  title: "Smoke test: tiny SYN"
  datasets: [syn_tiny]
  thesis_columns: {syn_tiny: syn}
  models: [pca, fc_ae]
  seeds: [0]
  scale: 100
  include_thesis_models: false
