# Few epochs: the tests and quick checks.
defaults:
  - default
  - _self_
epochs: 2
checkpoint_every: 1
progress: false
