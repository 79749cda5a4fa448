# A few iterations of every stage (tests, smoke runs of the workflow).
defaults:
  - default
  - _self_
name: tiny
pool_size: 20000
stages:
  chamfer:
    iterations: 20
    n_samples: 1000
  ot:
    iterations: 3
    ot_points: 200
