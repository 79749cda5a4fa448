# FAUST "unknown poses" (§7.1.2, Table 8.3): poses 8 and 9 of every individual are the test set.
defaults:
  - faust
  - _self_
name: faust_unknown_poses
params:
  protocol: unknown_poses
