# @package _global_
# Table 8.7 (§8.2.2): out-of-distribution generalization — a joint patch model trained on one
# dataset reconstructs another. Here GALLOP <-> BEAMS (BEAMS stands in for TRUCK; FAUST is not
# redistributable): trained on GALLOP, tested on the BEAMS components, and back.
defaults:
  - override /dataset: gallop
table:
  name: table_8_7
  thesis_table: "8.7"
  title: "Table 8.7: train here, test there (patch models across datasets)"
  datasets: [gallop, beams]
  models: [patch_pca, cosma_spatial, cosma_spectral]  # the CoSMAs at the thesis setting: their GALLOP runs are Table 8.2's
  seeds: [0, 1, 2]
  test_on:
    gallop: [beams]
    beams: [gallop]
  columns: [beams_from_gallop, horse_from_beams, camel_from_beams, elephant_from_beams, beams, horse, camel, elephant]
  thesis_columns:
    beams_from_gallop: truck_from_gallop
    horse_from_beams: null
    camel_from_beams: null
    elephant_from_beams: null
    beams: null
    horse: null
    camel: null
    elephant: null
  notes:
    - "RecErr, eq. (8.1), on the irregular test meshes in [-1, 1]; '<test>_from_<train>' = trained on <train>, evaluated on <test>; the plain columns are the runs on their own dataset for comparison."
    - "Thesis column of beams_from_gallop: TRUCK tested with a GALLOP-trained model (Table 8.7); BEAMS is our generated stand-in, so only indicative. The thesis has no BEAMS/TRUCK-trained model tested on GALLOP (it uses FAUST)."
