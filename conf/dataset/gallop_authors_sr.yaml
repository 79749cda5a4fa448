# The original authors' GALLOP SR frames (refinement level 4, SOURCES.md 1c), used as they are:
# no remeshing of ours, the patches recovered from their base meshes (prepare_sr, native).
# RecErr is then measured on these SR meshes themselves (identity maps), the authors' own
# "Mean Squared Error" frame: the control that separates our SR data from our CoSMA code
# (README, "Our CoSMAs on GALLOP"). Frames already normalized by the authors (norm_min/max).
defaults:
  - gallop
  - _self_
name: gallop_authors_sr
loader: gallop_sr
normalization:
  mode: none
report_columns: {horse_sr4: horse, camel_sr4: camel, elephant_sr4: elephant}
semiregular: native
