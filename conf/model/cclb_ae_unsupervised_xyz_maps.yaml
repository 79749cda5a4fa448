# Unsupervised CCLB-AE (Table 8.8) whose frame maps see the vertex coordinates: the unit-area,
# centred x, y, z appended five times to the WKS descriptors of the initial functional map
# (meshae.correspondence.maps.unsupervised_p2p_map's xyz_descriptors), then the default ZoomOut to
# k = 100. For animals posed in one coordinate frame. On the GALLOP camel the default (intrinsic)
# maps swap legs on most frames — mean geodesic error 0.151 over the 48 frames against the horse's
# 0.013 (results/cclb/gallop_camel/*/maps.json) — and the coordinates bring four probed frames to
# 0.018-0.021, the floor of the spectral recovery (the true map at 100 eigenvectors: 0.016-0.018);
# all 48 frames 0.030. The camel model at 48 epochs (table_8_8_camel_reduced, seed 0): 32.6, its test
# targets 36.3 from the truth (thesis 3.3). On the horse the coordinates cost a little (0.015 against
# 0.011 on two frames): not the default. Ten frames stay at 0.057-0.083 from the frame -> template
# ZoomOut; cclb_ae_unsupervised_xyz_reverse_maps runs it template -> frame (0.018, model 12.3).
defaults:
  - cclb_ae_unsupervised
  - _self_
name: cclb_ae_unsupervised_xyz_maps
frame_map_params:
  xyz_descriptors: 5
