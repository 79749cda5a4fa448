# Unsupervised CCLB-AE (Table 8.8) whose default frame maps (WKS -> k_init 30 -> ZoomOut to 100)
# run their ZoomOut template -> frame and transpose it back (unsupervised_p2p_map's
# reverse_zoomout; found on the camel, cclb_ae_unsupervised_xyz_reverse_maps). On the GALLOP horse
# a one-off probe gave 0.0117 against 0.0137 on frames 20 and 44, but all 48 frames are at 0.0137
# against the default's 0.0132 (max 0.0186 / 0.0196; cclb_maps' reports): no gain on the horse.
defaults:
  - cclb_ae_unsupervised
  - _self_
name: cclb_ae_unsupervised_reverse_maps
frame_map_params:
  reverse_zoomout: true
