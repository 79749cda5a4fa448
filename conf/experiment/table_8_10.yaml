# @package _global_
# Table 8.10 (§8.2.5): seconds per training epoch and the training loss after 50 epochs against
# the last, of Table 8.2's GALLOP runs (the same runs: the experiment composes table_8_2, so every
# run hash is the same). Built by workflow/rules/convergence.smk from the runs' run.json.
defaults:
  - table_8_2
  - _self_
table:
  name: table_8_10
  thesis_table: "8.10"
  title: "Table 8.10: seconds per training epoch and convergence on GALLOP (ours on this machine; thesis on an A100)"
  models: [cosma_spatial, cosma_spectral, cclb_ae]
  columns: []
  notes:
    - "Seconds per epoch: mean of the per-epoch times the training loop records (runs older than that record: train_seconds / epochs); mean ± std over the runs. Ours on the machine that trained them (threads: workflow/config.yaml), the thesis's on an Nvidia Tesla A100."
    - "'loss after 50 epochs vs last': 100 · (training loss at epoch 50 / at the last epoch − 1), the thesis's 'MSE 50 vs 150 epochs' when a run has its 150 epochs."
