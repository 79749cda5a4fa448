"""Spectral shape descriptors: heat and wave kernel signatures (§2.5), from a SpectralBasis.

* HKS [SOG09]: ``hks(x, t) = sum_i exp(-lambda_i t) phi_i(x)^2`` (the heat kernel k_t(x, x)),
  for ``t`` log-spaced in ``[4 ln 10 / lambda_max, 4 ln 10 / lambda_min]`` with
  ``lambda_min`` the smallest non-zero and ``lambda_max`` the largest eigenvalue of the basis.
* WKS [ASC11]: ``wks(x, e) = sum_i phi_i(x)^2 exp(-(e - log lambda_i)^2 / (2 sigma^2))`` over
  the non-zero eigenpairs, for ``e`` evenly spaced in ``[log lambda_min + 2 sigma,
  log lambda_max - 2 sigma]`` with ``sigma = variance * (log lambda_max - log lambda_min) / n_e``.

With ``scaled=True`` each column is divided by ``sum_i exp(-lambda_i t)`` (resp. the sum of the
Gaussian weights), the normalization of [SOG09] / [ASC11]. The descriptors are isometry
invariant but not scale invariant (a mesh scaled by s gives values divided by s^2): normalize
to unit area first (§2.5, §8.1).

pyFM (``pyfmaps``) computes the signatures: :func:`hks` and :func:`wks` call
``pyFM.signatures.HKS`` / ``WKS`` with the eigenpairs of a :class:`SpectralBasis` (any
Laplacian kind) and explicit time / energy lists. What is written here is the choice of those
lists (:func:`hks_times`, :func:`wks_energies`: the defaults of pyFM's ``auto_HKS`` /
``auto_WKS``, but measured from the smallest *non-zero* eigenvalue, so a mesh with several
components, hence several zero eigenvalues, gets the same range) and the input checks.
"""

from __future__ import annotations

import numpy as np
from pyFM.signatures.HKS_functions import HKS as _pyfm_hks
from pyFM.signatures.WKS_functions import WKS as _pyfm_wks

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
    """Heat kernel signature ``(n, n_times)`` (§2.5); ``times`` overrides the automatic range.

    Computed by pyFM (``pyFM.signatures.HKS``) from the basis' eigenpairs at these times.
    """
    times = hks_times(basis.evals, n_times) if times is None else np.asarray(times, dtype=np.float64).ravel()
    if np.any(times <= 0):
        raise ValueError("HKS times must be positive")
    return _pyfm_hks(basis.evals, basis.evecs, times, scaled=scaled)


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
    Computed by pyFM (``pyFM.signatures.WKS``) from the non-zero eigenpairs of the basis
    (:func:`nonzero_eigenvalue_mask`, the same relative threshold pyFM applies).
    """
    if (energies is None) != (sigma is None):
        raise ValueError("give both energies and sigma, or neither")
    if energies is None:
        energies, sigma = wks_energies(basis.evals, n_energies, variance)
    energies = np.asarray(energies, dtype=np.float64).ravel()
    if sigma <= 0:
        raise ValueError(f"sigma must be positive, got {sigma}")
    keep = nonzero_eigenvalue_mask(basis.evals)
    if not keep.any():
        raise ValueError("the WKS needs non-zero eigenvalues, the basis has none: use a larger k")
    return _pyfm_wks(basis.evals[keep], basis.evecs[:, keep], energies, float(sigma), scaled=scaled)
