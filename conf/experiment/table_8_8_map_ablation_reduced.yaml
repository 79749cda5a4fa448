# @package _global_
# Table 8.8 on the GALLOP horse (REDUCED, not the thesis setting): where the estimated maps' cost
# comes from. The unsupervised CCLB-AE, its training with the true maps everywhere (control), and
# the two halves: true maps in the encoder's pooling only, true loss targets only. The schedule,
# optimizer and seed of table_8_8_unsupervised_schedule_reduced (whose runs the first two share).
# `snakemake -c2 table_8_8_map_ablation_reduced` (~27 min per new model on a fast 2-core host).
defaults:
  - table_8_8_unsupervised_schedule_reduced
  - _self_
table:
  name: table_8_8_map_ablation_reduced
  title: "Table 8.8, REDUCED: which part of the unsupervised CCLB-AE the estimated maps cost, GALLOP horse, 48 epochs, the 150-epoch schedule compressed 3.1x (1 seed)"
  models: [cclb_ae_unsupervised, cclb_ae_unsupervised_true_pooling, cclb_ae_unsupervised_true_targets, cclb_ae_unsupervised_true_maps]
  notes:
    - "REDUCED: 48 of 150 epochs, lr 1e-3 decayed x0.7 after epochs 18 and 36, Adam beta2 = 0.99, dropout 0.5, L = L1 + 10 L2, one seed, the horse only (as table_8_8_unsupervised_schedule_reduced)."
    - "Controls, not methods: 'true pooling' encodes each frame through the latent basis of the true correspondence but trains on the estimated targets Pi V; 'true targets' trains on the true mesh but encodes through the estimated maps; 'true maps' uses the truth for both. RecErr, eq. (8.1), vertex by vertex against the true mesh, in [-1, 1]. Per-animal PCA on the horse: 0.069."
