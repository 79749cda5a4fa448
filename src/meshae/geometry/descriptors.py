"""Spectral shape descriptors: heat and wave kernel signatures (§2.5), from a SpectralBasis.

* HKS [SOG09]: ``hks(x, t) = sum_i exp(-lambda_i t) phi_i(x)^2`` (the heat kernel k_t(x, x)),
  for ``t`` log-spaced in ``[4 ln 10 / lambda_max, 4 ln 10 / lambda_min]`` with
  ``lambda_min`` the smallest non-zero and ``lambda_max`` the largest eigenvalue of the basis.
* WKS [ASC11]: ``wks(x, e) = sum_i phi_i(x)^2 exp(-(e - log lambda_i)^2 / (2 sigma^2))`` over
  the non-zero eigenpairs, for ``e`` evenly spaced in ``[log lambda_min + 2 sigma,
  log lambda_max - 2 sigma]`` with ``sigma = variance * (log lambda_max - log lambda_min) / n_e``.

With ``scaled=True`` each column is divided by ``sum_i exp(-lambda_i t)`` (resp. the sum of the
Gaussian weights), the normalization of [SOG09] / [ASC11]; these defaults follow pyFM's
``auto_HKS`` / ``auto_WKS`` conventions, so the values agree with ``pyFM.signatures`` given the
same eigenpairs. The descriptors are isometry invariant but not scale invariant (a mesh
scaled by s gives values divided by s^2): normalize to unit area first (§2.5, §8.1).

Written here rather than calling pyFM so they run on a :class:`SpectralBasis` of any
Laplacian kind and with explicit time/energy lists, vectorized over vertices and scales.
"""

from __future__ import annotations

import numpy as np

from meshae.geometry.spectral import SpectralBasis

__all__ = ["hks", "hks_times", "wks", "wks_energies", "nonzero_eigenvalue_mask"]

ZERO_EIGENVALUE_RTOL = 1e-8


def nonzero_eigenvalue_mask(evals: np.ndarray) -> np.ndarray:
    """Eigenvalues that are not numerically zero (relative to the largest, since they scale
    with 1 / area); more than one zero appears for a mesh with several components."""
    evals = np.asarray(evals, dtype=np.float64)
    if evals.size == 0 or evals.max() <= 0:
        return np.zeros(evals.shape, dtype=bool)
    return evals > ZERO_EIGENVALUE_RTOL * evals.max()


def _nonzero_range(evals: np.ndarray) -> tuple[float, float]:
    nonzero = np.asarray(evals, dtype=np.float64)[nonzero_eigenvalue_mask(evals)]
    if nonzero.size < 2:
        raise ValueError(
            f"descriptors need at least two non-zero eigenvalues, the basis has {nonzero.size}: use a larger k"
        )
    return float(nonzero.min()), float(nonzero.max())


def hks_times(evals: np.ndarray, n_times: int = 16) -> np.ndarray:
    """``n_times`` log-spaced times in ``[4 ln10 / lambda_max, 4 ln10 / lambda_min]`` [SOG09]."""
    if n_times < 1:
        raise ValueError(f"n_times must be >= 1, got {n_times}")
    low, high = _nonzero_range(evals)
    return np.geomspace(4.0 * np.log(10.0) / high, 4.0 * np.log(10.0) / low, n_times)


def hks(
    basis: SpectralBasis, n_times: int = 16, times: np.ndarray | None = None, scaled: bool = True
) -> np.ndarray:
    """Heat kernel signature ``(n, n_times)`` (§2.5); ``times`` overrides the automatic range."""
    times = hks_times(basis.evals, n_times) if times is None else np.asarray(times, dtype=np.float64).ravel()
    if np.any(times <= 0):
        raise ValueError("HKS times must be positive")
    weights = np.exp(-np.outer(times, basis.evals))  # (T, k)
    signature = np.square(basis.evecs) @ weights.T  # (n, T)
    if scaled:
        signature = signature / weights.sum(axis=1)[None, :]
    return signature


def wks_energies(evals: np.ndarray, n_energies: int = 100, variance: float = 7.0) -> tuple[np.ndarray, float]:
    """Log-energies and the Gaussian width sigma of the WKS [ASC11].

    Raises ValueError where the 2-sigma margins leave no range (``n_energies`` too small for
    ``variance``: ``n_energies`` must exceed ``4 * variance``).
    """
    low, high = _nonzero_range(evals)
    e_min, e_max = np.log(low), np.log(high)
    sigma = variance * (e_max - e_min) / n_energies
    start, stop = e_min + 2 * sigma, e_max - 2 * sigma
    if not stop > start:
        raise ValueError(
            f"{n_energies} WKS energies with variance {variance} leave no energy range: "
            f"use n_energies > {4 * variance:g} or a smaller variance"
        )
    return np.linspace(start, stop, n_energies), float(sigma)


def wks(
    basis: SpectralBasis,
    n_energies: int = 100,
    energies: np.ndarray | None = None,
    sigma: float | None = None,
    variance: float = 7.0,
    scaled: bool = True,
) -> np.ndarray:
    """Wave kernel signature ``(n, n_energies)`` (§2.5) over the non-zero eigenpairs.

    ``energies`` (log-energies) and ``sigma`` override the automatic choice (give both).
    """
    if (energies is None) != (sigma is None):
        raise ValueError("give both energies and sigma, or neither")
    if energies is None:
        energies, sigma = wks_energies(basis.evals, n_energies, variance)
    energies = np.asarray(energies, dtype=np.float64).ravel()
    if sigma <= 0:
        raise ValueError(f"sigma must be positive, got {sigma}")
    keep = nonzero_eigenvalue_mask(basis.evals)
    log_evals = np.log(basis.evals[keep])
    weights = np.exp(-np.square(energies[:, None] - log_evals[None, :]) / (2.0 * sigma**2))  # (E, k')
    signature = np.square(basis.evecs[:, keep]) @ weights.T  # (n, E)
    if scaled:
        signature = signature / weights.sum(axis=1)[None, :]
    return signature
