# Fig. 8.11 (§8.2.4), ablation of the spectral CoSMA: K = 4 Chebyshev polynomials per convolution (full model: 6);
# everything else as conf/model/cosma_spectral.yaml (thesis optimizer settings included).
defaults:
  - cosma_spectral
  - _self_
name: cosma_spectral_k4
K: 4
