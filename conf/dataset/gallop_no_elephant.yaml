# GALLOP without the elephant (horse and camel only), e.g. for the elephant-unseen study (Table 8.6).
defaults:
  - gallop
  - _self_
name: gallop_no_elephant
params:
  animals: [horse, camel]
