"""HKS / WKS (§2.5): agreement with pyFM's conventions and the defining properties.

pyFM computes the signatures (``meshae.geometry.descriptors`` calls ``pyFM.signatures``), so
agreeing with pyFM's ``auto_*`` checks only our time/energy ranges; the values themselves are
checked against closed forms: a cycle graph with its known eigen-decomposition, the t -> 0
limit of a complete basis, and the heat kernel of the unit sphere.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from geometry_meshes import unit_sphere
from meshae.geometry.descriptors import hks, hks_times, wks, wks_energies
from meshae.geometry.spectral import SpectralBasis, spectral_basis


@pytest.fixture(scope="module")
def ellipsoid():
    """An ellipsoid (axes 1, 0.8, 0.6): no repeated eigenvalues that k could cut through."""
    sphere = unit_sphere(3)
    return sphere.vertices * [1.0, 0.8, 0.6], sphere.faces


@pytest.fixture(scope="module")
def basis(ellipsoid):
    return spectral_basis(*ellipsoid, 40, cache=False)


def test_matches_pyfm_auto_signatures(basis):
    from pyFM.signatures.HKS_functions import auto_HKS
    from pyFM.signatures.WKS_functions import auto_WKS

    assert np.allclose(hks(basis, n_times=12), auto_HKS(basis.evals, basis.evecs, 12, scaled=True), rtol=1e-10)
    assert np.allclose(wks(basis, n_energies=60), auto_WKS(basis.evals, basis.evecs, 60, scaled=True), rtol=1e-10)


def _cycle_basis(n: int) -> SpectralBasis:
    """The complete, closed-form eigen-decomposition of the cycle graph C_n (unit masses).

    ``lambda = 2 - 2 cos(2 pi k / n)`` with eigenvectors ``sqrt(2/n) cos / sin(2 pi k x / n)``
    (``1/sqrt(n)`` and ``(-1)^x / sqrt(n)`` for ``k = 0`` and ``k = n/2``); no eigensolver involved.
    """
    x = np.arange(n)
    evals, evecs = [0.0], [np.full(n, 1 / np.sqrt(n))]
    for k in range(1, n // 2 + (n % 2)):
        angle = 2 * np.pi * k * x / n
        evals += [2 - 2 * np.cos(2 * np.pi * k / n)] * 2
        evecs += [np.sqrt(2 / n) * np.cos(angle), np.sqrt(2 / n) * np.sin(angle)]
    if n % 2 == 0:
        evals.append(4.0)
        evecs.append((-1.0) ** x / np.sqrt(n))
    evecs = np.column_stack(evecs)
    assert np.allclose(evecs.T @ evecs, np.eye(n))  # orthonormal and complete
    return SpectralBasis(np.array(evals), evecs, np.ones(n))


def test_known_eigendecomposition_of_the_cycle_graph():
    """On C_n every vertex sees the same spectrum, ``sum over an eigenspace phi(x)^2 = dim / n``, so
    ``HKS(x, t) = 1/n sum_i exp(-lambda_i t)`` and ``WKS(x, e) = 1/n sum_{i: lambda_i > 0} w_i(e)``;
    scaled, both are ``1/n``."""
    n = 12
    basis = _cycle_basis(n)
    times = np.array([1e-3, 0.1, 1.0, 10.0])
    expected_hks = np.exp(-np.outer(times, basis.evals)).sum(axis=1) / n
    np.testing.assert_allclose(hks(basis, times=times, scaled=False), np.broadcast_to(expected_hks, (n, 4)), rtol=1e-12)
    np.testing.assert_allclose(hks(basis, n_times=10), 1.0 / n, rtol=1e-12)
    energies, sigma = np.array([0.0, 0.5, 1.0]), 0.4
    log_nonzero = np.log(basis.evals[1:])
    expected_wks = np.exp(-((energies[:, None] - log_nonzero[None]) ** 2) / (2 * sigma**2)).sum(axis=1) / n
    np.testing.assert_allclose(
        wks(basis, energies=energies, sigma=sigma, scaled=False), np.broadcast_to(expected_wks, (n, 3)), rtol=1e-12
    )
    np.testing.assert_allclose(wks(basis, n_energies=40, variance=2.0), 1.0 / n, rtol=1e-12)


def test_hks_tends_to_the_inverse_mass_as_t_goes_to_zero():
    """With a complete M-orthonormal basis ``Phi Phi^T = M^-1``, so ``k_t(x, x) -> 1 / m_x`` as t -> 0."""
    mesh = unit_sphere(1)  # 42 vertices: all 42 eigenpairs (dense solver)
    complete = spectral_basis(mesh, None, mesh.vertices.shape[0], cache=False)
    early = hks(complete, times=np.array([1e-9]), scaled=False)[:, 0]
    np.testing.assert_allclose(early, 1.0 / complete.mass, rtol=1e-6)
    np.testing.assert_allclose(hks(_cycle_basis(9), times=np.array([1e-12]), scaled=False), 1.0, rtol=1e-10)


def test_hks_of_the_unit_sphere_is_its_heat_kernel():
    """Unit sphere: eigenvalues ``l(l+1)`` (multiplicity ``2l+1``) and, by the addition theorem,
    ``k_t(x, x) = sum_l (2l+1) / (4 pi) exp(-l(l+1) t)`` at every x. k = 16 takes l = 0..3 whole;
    the discrete Laplacian of an icosphere (642 V) agrees to about 1 %."""
    basis = spectral_basis(unit_sphere(3), None, 16, cache=False)
    degrees = np.arange(4)
    np.testing.assert_allclose(basis.evals, np.repeat(degrees * (degrees + 1), 2 * degrees + 1), rtol=2e-2, atol=1e-9)
    times = np.array([0.05, 0.2, 1.0])
    exact = ((2 * degrees + 1) / (4 * np.pi) * np.exp(-np.outer(times, degrees * (degrees + 1)))).sum(axis=1)
    np.testing.assert_allclose(hks(basis, times=times, scaled=False), np.broadcast_to(exact, (642, 3)), rtol=2e-2)
    # scaled by sum_i exp(-lambda_i t) (resp. the WKS weights) both become 1 / area = 1 / (4 pi)
    np.testing.assert_allclose(hks(basis, n_times=8), 1 / (4 * np.pi), rtol=2e-2)
    np.testing.assert_allclose(wks(basis, n_energies=60), 1 / (4 * np.pi), rtol=2e-2)


def test_time_and_energy_ranges(basis):
    times = hks_times(basis.evals, 8)
    assert np.isclose(times[0], 4 * np.log(10) / basis.evals[-1])
    assert np.isclose(times[-1], 4 * np.log(10) / basis.evals[1])  # smallest non-zero
    assert np.allclose(np.diff(np.log(times)), np.log(times[1] / times[0]))  # log-spaced
    energies, sigma = wks_energies(basis.evals, 100, variance=7.0)
    span = np.log(basis.evals[-1]) - np.log(basis.evals[1])
    assert np.isclose(sigma, 7.0 * span / 100)
    assert np.isclose(energies[0], np.log(basis.evals[1]) + 2 * sigma)
    assert np.isclose(energies[-1], np.log(basis.evals[-1]) - 2 * sigma)
    with pytest.raises(ValueError, match="energy range"):
        wks_energies(basis.evals, 16)


def test_unscaled_hks_decreases_in_time(basis):
    signature = hks(basis, n_times=20, scaled=False)
    assert signature.shape == (basis.evecs.shape[0], 20)
    assert np.all(np.diff(signature, axis=1) < 0)
    # as t grows the heat kernel tends to 1 / area (only the constant eigenvector remains)
    late = hks(basis, times=np.array([1e4]), scaled=False)[:, 0]
    assert np.allclose(late, 1.0 / basis.mass.sum(), rtol=1e-6)


def test_invariant_under_rigid_motion(ellipsoid, basis):
    vertices, faces = ellipsoid
    rotation = Rotation.from_euler("xyz", [0.3, -1.1, 2.0]).as_matrix()
    moved = vertices @ rotation.T + [2.0, -5.0, 0.5]
    moved_basis = spectral_basis(moved, faces, 40, cache=False)
    assert np.allclose(hks(moved_basis), hks(basis), rtol=1e-6, atol=1e-10)
    assert np.allclose(wks(moved_basis), wks(basis), rtol=1e-6, atol=1e-10)


def test_scale_behaviour(ellipsoid, basis):
    vertices, faces = ellipsoid
    scale = 2.5
    scaled_basis = spectral_basis(vertices * scale, faces, 40, cache=False)
    assert np.allclose(scaled_basis.evals, basis.evals / scale**2, rtol=1e-8, atol=1e-12)
    # with the automatic ranges the signatures of a mesh scaled by s are divided by s^2
    assert np.allclose(hks(scaled_basis), hks(basis) / scale**2, rtol=1e-6)
    assert np.allclose(wks(scaled_basis), wks(basis) / scale**2, rtol=1e-6)


def test_wks_ignores_zero_modes_and_needs_two_nonzero():
    sphere = unit_sphere(2)
    basis = spectral_basis(sphere, None, 10, cache=False)
    signature = wks(basis, n_energies=50)
    assert np.all(signature > 0) and np.all(np.isfinite(signature))
    tiny = SpectralBasis(basis.evals[:2], basis.evecs[:, :2], basis.mass)
    with pytest.raises(ValueError, match="non-zero eigenvalues"):
        hks(tiny)
