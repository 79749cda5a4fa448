"""HKS / WKS (§2.5): agreement with pyFM's conventions and the defining properties."""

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
