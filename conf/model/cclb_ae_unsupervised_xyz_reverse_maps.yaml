# Unsupervised CCLB-AE (Table 8.8) on coordinate-aware frame maps (cclb_ae_unsupervised_xyz_maps:
# the unit-area x, y, z five times among the WKS descriptors) whose ZoomOut runs template -> frame
# and is transposed back (meshae.correspondence.maps.unsupervised_p2p_map's reverse_zoomout).
# On the GALLOP camel the frame -> template ZoomOut of the xyz maps leaves ten of the 48 frames at a
# geodesic error of 0.057-0.083 (frames 4, 5, 8, 17, 18 and their repeats 28, 29, 32, 41, 42; two of
# them test frames), from initial maps as good as the others'; the reversed ZoomOut brings frames 4
# and 17 to 0.020 and all 48 frames to 0.018 (max 0.026) against 0.030 (max 0.083)
# (results/cclb/gallop_camel/cclb_ae_unsupervised_xyz_reverse_maps/*/maps.json, per_frame). The
# CCLB-AE applies the setting to the frame -> template map (the loss targets) only; the pooling's
# template -> frame map runs its ZoomOut that way already. The camel model at 48 epochs
# (table_8_8_camel_reduced, seed 0): 12.3 against the forward maps' 32.6, its test targets 21.3
# from the truth against 36.3 (thesis 3.3).
defaults:
  - cclb_ae_unsupervised_xyz_maps
  - _self_
name: cclb_ae_unsupervised_xyz_reverse_maps
frame_map_params:
  reverse_zoomout: true
