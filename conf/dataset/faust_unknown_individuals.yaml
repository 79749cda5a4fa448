# FAUST "unknown individuals" (§7.1.2, Table 8.3): individuals 8 and 9 are the test set.
defaults:
  - faust
  - _self_
name: faust_unknown_individuals
params:
  protocol: unknown_individuals
