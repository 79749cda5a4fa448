# Table 8.9 row "w/o spectral pooling": global average pooling (k1 = k2 = 1, F = 1,040) with the
# true maps; the averaged features duplicated on the template ([LBBM18]).
defaults:
  - global_pooling
  - _self_
name: global_pooling_supervised
maps: supervised
lambda_rec: 0.0
dropout: 0.0  # true maps: no dropout (§8.1 applies it with unsupervised maps only)
