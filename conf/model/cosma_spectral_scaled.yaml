# OURS, not the thesis: the spectral CoSMA of conf/model/cosma_spectral.yaml with its centred
# input patches scaled to unit RMS (patch_scale: auto, fitted on the training patches; the
# reconstruction is scaled back, so RecErr and the loss stay in the mesh's units).
# Why: at rl = 4 a patch spans a few hundredths of the [-1, 1] frame, the pre-activations stay
# near 0.01 and ELU is linear to first order there: the thesis-input model trains to an
# effectively linear network (ELU -> identity changes its loss by < 1 %).
# Finding (30 epochs, seed 0, GALLOP): scaled, the network is nonlinear (ELU -> identity triples its
# loss) but RecErr is the same (1.75 / 6.09 / 32.9 against 1.75 / 5.98 / 32.9 unscaled): a NEGATIVE
# result, kept as a control row of Table 8.2 reduced (README, "Our CoSMAs on GALLOP").
defaults:
  - cosma_spectral
  - _self_
name: cosma_spectral_scaled
patch_scale: auto
