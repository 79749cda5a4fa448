# Unsupervised CCLB-AE (Table 8.8) whose default frame maps (WKS -> k_init 30 -> ZoomOut to 100)
# run their ZoomOut template -> frame and transpose it back (unsupervised_p2p_map's
# reverse_zoomout; found on the camel, cclb_ae_unsupervised_xyz_reverse_maps). On the GALLOP horse
# it lowers the frames' geodesic error from 0.0137 to 0.0117 on frames 20 and 44 (one-off probe).
defaults:
  - cclb_ae_unsupervised
  - _self_
name: cclb_ae_unsupervised_reverse_maps
frame_map_params:
  reverse_zoomout: true
