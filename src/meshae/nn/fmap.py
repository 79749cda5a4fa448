"""Differentiable functional maps from learned features, the building block of unsupervised deep
functional-map networks (§4.4; [HAGO23] learns the thesis's unsupervised maps this way).

* :func:`resolvent_mask` — the resolvent Laplacian-commutativity weights of Ren et al. (2019),
  ``D_ij = |R(λ_i^t) - R(λ_j^s)|^2`` with ``R(λ) = (λ^γ i + 1)^{-1}`` on eigenvalues scaled by the
  larger maximum; zero where the spectra agree.
* :func:`regularized_fmap` — the functional map of eq. (2.9)'s form with that mask as the
  commutativity term, ``argmin_C |C A - B|^2 + w Σ_ij D_ij C_ij^2``, solved exactly: the penalty
  is diagonal per row, so each row is one ``k_s × k_s`` linear system, and all rows are solved in
  one batched call (the authors loop over rows).
* :func:`fmap_structure_loss` — the unsupervised losses on both directions: bijectivity
  ``|C_st C_ts - I|^2 + |C_ts C_st - I|^2`` and orthogonality ``|C_stᵀ C_st - I|^2 + |C_tsᵀ C_ts - I|^2``.

Written here because no package on PyPI offers them differentiably in torch (pyFM's energies are
NumPy/SciPy objectives for one pair). Maps follow :mod:`meshae.correspondence.maps`: ``C_st``
takes spectral coefficients on the source to the target, ``(k_t, k_s)``. Used by
``benchmarks/bench_learned_map_floor.py``.
"""

from __future__ import annotations

import torch

__all__ = ["resolvent_mask", "regularized_fmap", "fmap_structure_loss"]


def resolvent_mask(evals_source: torch.Tensor, evals_target: torch.Tensor, gamma: float = 0.5) -> torch.Tensor:
    """``(k_t, k_s)`` resolvent commutativity weights (module docstring)."""
    if evals_source.ndim != 1 or evals_target.ndim != 1:
        raise ValueError(f"eigenvalues must be 1-D, got shapes {tuple(evals_source.shape)}, {tuple(evals_target.shape)}")
    scale = torch.maximum(evals_source.max(), evals_target.max()).clamp_min(torch.finfo(evals_source.dtype).tiny)
    source = (evals_source.clamp_min(0) / scale) ** gamma
    target = (evals_target.clamp_min(0) / scale) ** gamma
    real = target[:, None] / (target[:, None] ** 2 + 1) - source[None, :] / (source[None, :] ** 2 + 1)
    imaginary = 1 / (target[:, None] ** 2 + 1) - 1 / (source[None, :] ** 2 + 1)
    return real ** 2 + imaginary ** 2


def regularized_fmap(coeffs_source: torch.Tensor, coeffs_target: torch.Tensor, evals_source: torch.Tensor,
                     evals_target: torch.Tensor, weight: float = 100.0, gamma: float = 0.5) -> torch.Tensor:
    """``C_st (k_t, k_s)`` from the features' spectral coefficients ``A = Φ_sᵀ M_s F_s (k_s, d)`` and
    ``B = Φ_tᵀ M_t F_t (k_t, d)`` (module docstring; the authors' stage 1: ``w = 100``, ``γ = 0.5``)."""
    k_s, k_t = coeffs_source.shape[0], coeffs_target.shape[0]
    if coeffs_source.shape[1] != coeffs_target.shape[1]:
        raise ValueError(f"source and target need the same features, got {coeffs_source.shape[1]} and {coeffs_target.shape[1]}")
    if evals_source.shape != (k_s,) or evals_target.shape != (k_t,):
        raise ValueError(f"need {k_s} source and {k_t} target eigenvalues, got {tuple(evals_source.shape)}, "
                         f"{tuple(evals_target.shape)}")
    gram = coeffs_source @ coeffs_source.T
    rhs = coeffs_target @ coeffs_source.T  # (k_t, k_s): row i of C solves (A Aᵀ + w diag(D_i)) c_i = (B Aᵀ)_i
    systems = gram[None] + weight * torch.diag_embed(resolvent_mask(evals_source, evals_target, gamma))
    return torch.linalg.solve(systems, rhs[:, :, None])[:, :, 0]


def fmap_structure_loss(c_st: torch.Tensor, c_ts: torch.Tensor, bijectivity: float = 1.0,
                        orthogonality: float = 1.0) -> torch.Tensor:
    """Bijectivity and orthogonality of a pair of square maps (module docstring)."""
    if c_st.shape != c_ts.shape[::-1] or c_st.shape[0] != c_st.shape[1]:
        raise ValueError(f"need square maps of one size both ways, got {tuple(c_st.shape)} and {tuple(c_ts.shape)}")
    eye = torch.eye(c_st.shape[0], dtype=c_st.dtype, device=c_st.device)
    loss = c_st.new_zeros(())
    if bijectivity:
        loss = loss + bijectivity * (((c_st @ c_ts - eye) ** 2).sum() + ((c_ts @ c_st - eye) ** 2).sum())
    if orthogonality:
        loss = loss + orthogonality * (((c_st.T @ c_st - eye) ** 2).sum() + ((c_ts.T @ c_ts - eye) ** 2).sum())
    return loss
