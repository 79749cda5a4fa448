"""Spectral basis of a mesh: the first k Laplace-Beltrami eigenpairs (§2.3.2, eqs. 2.7-2.8).

Solves the generalized eigenproblem ``L phi_i = lambda_i M phi_i`` (eq. 2.7) for the k
smallest eigenvalues with ``scipy.sparse.linalg.eigsh`` in shift-invert mode around a
slightly negative shift (``L - sigma M`` is then positive definite even though L is
singular, so the factorization exists for meshes with several components, i.e. several
zero eigenvalues). Eigenvectors are returned M-orthonormal (``Phi^T M Phi = I``), which
makes ``Phi^dagger = Phi^T M`` a left inverse for eq. (2.8) (the pseudo-inverse in the
area-weighted inner product; the Euclidean one is an option): :func:`project` and
:func:`reconstruct`.

Results are cached on disk keyed by the content of (V, F) and the parameters
(:class:`meshae.utils.cache.NpzCache` in :func:`meshae.paths.cache_dir`).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from meshae.errors import MeshDataError
from meshae.geometry.laplacian import as_vertices_faces, laplacian
from meshae.paths import cache_dir
from meshae.utils.cache import NpzCache, content_hash

__all__ = ["SpectralBasis", "spectral_basis", "solve_generalized_eigenproblem", "project", "reconstruct"]

SPECTRAL_CACHE_VERSION = 1
CACHE_NAMESPACE = "spectral"
DENSE_SIZE_LIMIT = 100  # up to this many vertices a dense generalized eigh (exact, any k)
DEFAULT_RELATIVE_SHIFT = 1e-2  # shift = -1e-2 / (total mass): -0.01 on a unit-area mesh
LOG_SIZE = 5000  # eigenproblems of at least this many vertices (seconds to minutes) are logged at INFO

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SpectralBasis:
    """First k eigenpairs of ``L phi = lambda M phi`` (eq. 2.7).

    Attributes:
        evals: ``(k,)`` ascending, ``>= 0`` (round-off negatives clamped to 0).
        evecs: ``(n, k)``, M-orthonormal columns.
        mass: ``(n,)`` diagonal of the (lumped) mass matrix M.
    """

    evals: np.ndarray
    evecs: np.ndarray
    mass: np.ndarray

    @property
    def k(self) -> int:
        return int(self.evals.shape[0])

    def truncate(self, k: int) -> "SpectralBasis":
        """The first ``k`` eigenpairs."""
        if not 1 <= k <= self.k:
            raise ValueError(f"cannot truncate a basis of {self.k} eigenpairs to {k}")
        return SpectralBasis(self.evals[:k], self.evecs[:, :k], self.mass)


def _m_orthonormalize(evecs: np.ndarray, mass: sp.spmatrix) -> np.ndarray:
    """Re-orthonormalize in the M inner product (ARPACK leaves round-off inside repeated
    eigenvalues, e.g. the (2l+1)-fold sphere spectrum)."""
    gram = evecs.T @ (mass @ evecs)
    gram = 0.5 * (gram + gram.T)
    upper = scipy.linalg.cholesky(gram, lower=False)
    return scipy.linalg.solve_triangular(upper, evecs.T, trans="T", lower=False).T


def solve_generalized_eigenproblem(
    stiffness: sp.spmatrix, mass: sp.spmatrix, k: int, sigma: float | None = None, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """k smallest eigenpairs of ``stiffness phi = lambda mass phi`` (ascending, M-orthonormal).

    ``sigma`` defaults to ``-1e-2 / trace(M)``; if ARPACK fails the shift is moved further
    from 0 (up to three times) before giving up with a clear error.
    """
    n = stiffness.shape[0]
    if not 1 <= k <= n:
        raise ValueError(f"k must be in 1..{n} (number of vertices), got {k}")
    if n <= DENSE_SIZE_LIMIT or k >= n - 1:
        evals, evecs = scipy.linalg.eigh(
            stiffness.toarray(), mass.toarray(), subset_by_index=[0, k - 1]
        )
    else:
        total_mass = float(mass.diagonal().sum())
        shift = -DEFAULT_RELATIVE_SHIFT / total_mass if sigma is None else float(sigma)
        if shift >= 0:
            raise ValueError(f"the shift sigma must be negative (L is singular), got {shift}")
        start = np.random.default_rng(seed).standard_normal(n)  # fixed start: reproducible
        level = logging.INFO if n >= LOG_SIZE else logging.DEBUG
        log.log(level, "eigenbasis: %d eigenpairs of a %d-vertex Laplacian (eigsh, shift-invert) ...", k, n)
        began = time.perf_counter()
        failure: Exception | None = None
        for attempt in range(4):
            try:
                evals, evecs = spla.eigsh(
                    stiffness.tocsc(), k=k, M=mass.tocsc(), sigma=shift * 10.0**attempt, which="LM", v0=start
                )
                break
            except (spla.ArpackNoConvergence, spla.ArpackError, RuntimeError) as error:
                failure = error
                log.warning("eigenbasis: eigsh failed with shift %g (%s); moving the shift", shift * 10.0**attempt, error)
        else:
            raise MeshDataError(f"eigsh found no {k} eigenpairs (shift {shift:g}): {failure}")
        log.log(level, "eigenbasis: %d eigenpairs of the %d-vertex Laplacian in %.1f s", k, n, time.perf_counter() - began)
    order = np.argsort(evals)
    evals, evecs = np.maximum(evals[order], 0.0), evecs[:, order]
    return evals, _m_orthonormalize(evecs, mass)


def spectral_basis(
    vertices: Any,
    faces: np.ndarray | None,
    k: int,
    kind: str = "robust",
    cache: bool = True,
    sigma: float | None = None,
) -> SpectralBasis:
    """First ``k`` Laplace-Beltrami eigenpairs of a mesh (§2.3.2, eq. 2.7).

    ``vertices`` may be a :class:`Mesh` (then ``faces=None``). ``kind`` selects the operator
    (see :func:`meshae.geometry.laplacian.laplacian`). With ``cache`` the result is loaded
    from / stored to the content-keyed disk cache; a changed coordinate changes the key.
    """
    vertices, faces = as_vertices_faces(vertices, faces)
    if not 1 <= k <= vertices.shape[0]:
        raise ValueError(f"k must be in 1..{vertices.shape[0]} (number of vertices), got {k}")

    def compute() -> dict[str, np.ndarray]:
        stiffness, mass = laplacian(vertices, faces, kind=kind)
        evals, evecs = solve_generalized_eigenproblem(stiffness, mass, k, sigma=sigma)
        return {"evals": evals, "evecs": evecs, "mass": mass.diagonal().copy()}

    if cache:
        key = content_hash(
            vertices, faces, params={"k": k, "kind": kind, "sigma": sigma, "version": SPECTRAL_CACHE_VERSION}
        )
        arrays = NpzCache(cache_dir(), CACHE_NAMESPACE).get_or_compute(key, compute)
    else:
        arrays = compute()
    return SpectralBasis(evals=arrays["evals"], evecs=arrays["evecs"], mass=arrays["mass"])


def project(
    basis: SpectralBasis, features: np.ndarray, k: int | None = None, inner_product: str = "mass"
) -> np.ndarray:
    """Spectral coefficients ``A = Phi^dagger F`` (eq. 2.8), ``(k, ...)``.

    ``inner_product="mass"`` (default): ``Phi^dagger = Phi^T M``, the pseudo-inverse in the
    area-weighted inner product (least squares weighted by vertex area, so the result does
    not depend on the sampling density). ``"euclidean"``: the plain Moore-Penrose
    pseudo-inverse ``(Phi^T Phi)^-1 Phi^T`` of eq. (2.8) read literally. Both are left
    inverses of ``Phi``: a function in the span is recovered exactly either way.
    """
    features = np.asarray(features, dtype=np.float64)
    if features.shape[0] != basis.evecs.shape[0]:
        raise ValueError(
            f"features have {features.shape[0]} rows but the basis has {basis.evecs.shape[0]} vertices"
        )
    k = basis.k if k is None else k
    if not 1 <= k <= basis.k:
        raise ValueError(f"k must be in 1..{basis.k}, got {k}")
    evecs = basis.evecs[:, :k]
    if inner_product == "mass":
        weighted = features * basis.mass.reshape((-1,) + (1,) * (features.ndim - 1))
        return evecs.T @ weighted
    if inner_product == "euclidean":
        flat = features.reshape(features.shape[0], -1)
        coefficients = np.linalg.lstsq(evecs, flat, rcond=None)[0]
        return coefficients.reshape((k,) + features.shape[1:])
    raise ValueError(f"unknown inner_product {inner_product!r}: use 'mass' or 'euclidean'")


def reconstruct(basis: SpectralBasis, coefficients: np.ndarray) -> np.ndarray:
    """Vertex-wise features ``Phi A`` from the first ``len(A)`` coefficients (eq. 2.8 inverted)."""
    coefficients = np.asarray(coefficients, dtype=np.float64)
    k = coefficients.shape[0]
    if k > basis.k:
        raise ValueError(f"{k} coefficients but the basis has only {basis.k} eigenvectors")
    return basis.evecs[:, :k] @ coefficients
