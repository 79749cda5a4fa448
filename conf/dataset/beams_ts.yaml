# BEAMS under the time-series protocol of §9.2.2 (Table 9.5): "the same 30% of the simulations
# are provided for training and optimizing the predictors as for training the CCLB-autoencoder".
# 10 of the 32 simulations (first 70% of their steps) train the collection model; their complete
# series train the predictors; the other 22 simulations, never seen, are predicted.
defaults:
  - beams
  - _self_
name: beams_ts
params:
  n_test_simulations: 22
