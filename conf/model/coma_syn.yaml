# CoMA for SYN as Table 8.5: hr = 10 and a 10-vertex coarsest level (153 -> 77 -> 39 -> 20 -> 10,
# factors 2: factor 4 cannot be applied four times to 153 vertices) -> 25,901 parameters, the
# thesis's count. Otherwise conf/model/coma.yaml.
defaults:
  - coma
  - _self_
name: coma_syn
latent_dim: 10
downsampling_factors: [2, 2, 2, 2]
