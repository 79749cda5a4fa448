# @package _global_
# REDUCED setting of Table 8.7's "from BEAMS" direction: the 15-epoch BEAMS CoSMAs of
# table_8_4_cosma_reduced (the same runs: a run's directory does not depend on the table) tested
# on the GALLOP animals. Not the thesis setting (table_8_7: 150 epochs, 3 seeds, both directions).
defaults:
  - beams
  - _self_
model:
  train:
    epochs: 15
table:
  name: table_8_7_cosma_reduced
  thesis_table: "8.7"
  title: "Table 8.7, GALLOP from BEAMS, CoSMAs in a REDUCED setting (15 epochs, 1 seed)"
  datasets: [beams]
  models: [patch_pca, cosma_spectral, cosma_spatial]
  seeds: [0]
  test_on:
    beams: [gallop]
  columns: [horse_from_beams, camel_from_beams, elephant_from_beams, beams]
  thesis_columns:
    horse_from_beams: null
    camel_from_beams: null
    elephant_from_beams: null
    beams: null
  include_thesis_models: false
  notes:
    - "REDUCED: 15 of 150 epochs, one seed. '<test>_from_beams' = trained on BEAMS' six components, evaluated on the GALLOP test frames; RecErr, eq. (8.1), on the irregular meshes in [-1, 1]."
    - "The thesis has no TRUCK-trained model tested on GALLOP; its nearest row is YARIS from TRUCK (spectral 4.5, spatial 20.2)."
