# @package _global_
# Table 8.5 (§8.2.1): SYN, errors x100; hr = 10.
defaults:
  - syn
  - _self_
table:
  name: table_8_5
  title: "Table 8.5: reconstruction errors (x100) on SYN"
