"""Spectral basis (§2.3.2, eqs. 2.7-2.8): the unit sphere's spectrum, M-orthonormality,
projection, several components, and the disk cache."""

from __future__ import annotations

import numpy as np
import pytest

import meshae.geometry.spectral as spectral
from geometry_meshes import two_disjoint_spheres, unit_sphere
from meshae.geometry.laplacian import laplacian
from meshae.paths import cache_dir
from meshae.utils.cache import NpzCache, content_hash

SPHERE_TOLERANCE = 0.01  # relative; icosphere(4) is within 0.4 % of l(l+1) for l <= 3


@pytest.fixture(scope="module")
def sphere():
    return unit_sphere(4)  # 2,562 vertices


@pytest.fixture(scope="module", params=["robust", "cotan"])
def sphere_basis(request, sphere):
    return request.param, spectral.spectral_basis(sphere, None, 16, kind=request.param, cache=False)


def test_unit_sphere_eigenvalues_are_l_times_l_plus_one(sphere_basis):
    _, basis = sphere_basis
    assert abs(basis.evals[0]) < 1e-8
    expected = np.repeat([2.0, 6.0, 12.0], [3, 5, 7])  # l(l+1) with multiplicity 2l+1
    assert np.allclose(basis.evals[1:16], expected, rtol=SPHERE_TOLERANCE)
    assert np.all(np.diff(basis.evals) >= 0)


def test_eigenvectors_are_m_orthonormal_and_solve_the_problem(sphere, sphere_basis):
    kind, basis = sphere_basis
    gram = basis.evecs.T @ (basis.mass[:, None] * basis.evecs)
    assert np.abs(gram - np.eye(basis.k)).max() < 1e-10
    L, M = laplacian(sphere, kind=kind)
    residual = L @ basis.evecs - (M @ basis.evecs) * basis.evals[None, :]
    assert np.abs(residual).max() < 1e-8 * np.abs(L @ basis.evecs).max() + 1e-10


def test_sphere_coordinates_live_in_the_first_four_eigenvectors(sphere, sphere_basis):
    _, basis = sphere_basis
    coefficients = spectral.project(basis, sphere.vertices, k=4)  # eq. (2.8)
    assert coefficients.shape == (4, 3)
    rebuilt = spectral.reconstruct(basis, coefficients)
    assert np.abs(rebuilt - sphere.vertices).max() < 1e-2  # x, y, z are l = 1 harmonics
    # coefficients of a function in the span are recovered exactly
    weights = np.random.default_rng(0).standard_normal((basis.k, 2))
    assert np.allclose(spectral.project(basis, basis.evecs @ weights), weights)
    assert np.allclose(spectral.project(basis, basis.evecs @ weights, inner_product="euclidean"), weights)
    # outside the span the two pseudo-inverses differ, but both reconstruct x, y, z
    euclidean = spectral.project(basis, sphere.vertices, k=4, inner_product="euclidean")
    assert np.abs(spectral.reconstruct(basis, euclidean) - sphere.vertices).max() < 1e-2


def test_dense_and_sparse_solvers_agree(monkeypatch):
    small = unit_sphere(2)  # 162 vertices
    L, M = laplacian(small, kind="robust")
    monkeypatch.setattr(spectral, "DENSE_SIZE_LIMIT", 10**6)
    evals_dense, evecs_dense = spectral.solve_generalized_eigenproblem(L, M, 9)  # 9 = 1 + 3 + 5: whole l <= 2
    monkeypatch.setattr(spectral, "DENSE_SIZE_LIMIT", 0)
    evals_sparse, evecs_sparse = spectral.solve_generalized_eigenproblem(L, M, 9)  # eigsh
    assert np.allclose(evals_sparse, evals_dense, atol=1e-8, rtol=1e-8)
    # the same eigenspaces: projectors onto span(Phi) in the M inner product agree
    p_dense = evecs_dense @ (evecs_dense.T @ M)
    p_sparse = evecs_sparse @ (evecs_sparse.T @ M)
    assert np.abs(p_dense - p_sparse).max() < 1e-7


def test_two_components_give_two_zero_eigenvalues():
    mesh = two_disjoint_spheres(2)
    basis = spectral.spectral_basis(mesh, None, 8, cache=False)
    assert np.all(basis.evals[:2] < 1e-8) and basis.evals[2] > 1.0
    gram = basis.evecs.T @ (basis.mass[:, None] * basis.evecs)
    assert np.abs(gram - np.eye(8)).max() < 1e-10
    assert np.allclose(basis.evals[2:8], 2.0, rtol=0.02)  # each sphere's l = 1 triplet


def test_graph_laplacian_kinds_work_with_identity_mass(sphere):
    basis = spectral.spectral_basis(sphere, None, 5, kind="normalized", cache=False)
    assert np.allclose(basis.mass, 1.0)
    assert abs(basis.evals[0]) < 1e-10 and basis.evals[-1] < 2.0


def test_cache_hit_and_key_changes(sphere, monkeypatch):
    small = unit_sphere(3)
    params = {"k": 6, "kind": "robust", "sigma": None, "version": spectral.SPECTRAL_CACHE_VERSION}
    key = content_hash(small.vertices, small.faces, params=params)
    path = NpzCache(cache_dir(), spectral.CACHE_NAMESPACE).path_for(key)
    if path.exists():
        path.unlink()
    first = spectral.spectral_basis(small.vertices, small.faces, 6)
    assert path.exists()

    def no_recompute(*args, **kwargs):
        raise AssertionError("the cached basis should have been loaded")

    monkeypatch.setattr(spectral, "laplacian", no_recompute)
    second = spectral.spectral_basis(small.vertices, small.faces, 6)
    assert np.array_equal(first.evecs, second.evecs) and np.array_equal(first.evals, second.evals)
    moved = small.vertices.copy()
    moved[0, 0] += 1e-9
    assert content_hash(moved, small.faces, params=params) != key
    with pytest.raises(AssertionError, match="cached"):
        spectral.spectral_basis(moved, small.faces, 6)  # a different key: not served from cache
    with pytest.raises(AssertionError, match="cached"):
        spectral.spectral_basis(small.vertices, small.faces, 7)


def test_bad_requests(sphere):
    with pytest.raises(ValueError, match="k must be"):
        spectral.spectral_basis(sphere, None, 0, cache=False)
    basis = spectral.spectral_basis(unit_sphere(1), None, 4, cache=False)
    with pytest.raises(ValueError, match="rows"):
        spectral.project(basis, np.zeros((3, 3)))
    with pytest.raises(ValueError, match="inner_product"):
        spectral.project(basis, np.zeros((42, 3)), inner_product="l1")
    with pytest.raises(ValueError):
        basis.truncate(5)
    assert basis.truncate(2).evecs.shape == (42, 2)


@pytest.mark.shared_data
def test_semiregular_frame_with_zero_area_faces(shared_data):
    from geometry_meshes import load_npz_frame

    mesh = load_npz_frame(shared_data / "gallop/semiregular/elephant_gallop_r4.npz")  # 16 zero-area faces
    basis = spectral.spectral_basis(mesh, None, 8, cache=False)
    assert np.all(np.isfinite(basis.evecs)) and abs(basis.evals[0]) < 1e-8 and basis.evals[1] > 0
    gram = basis.evecs.T @ (basis.mass[:, None] * basis.evecs)
    assert np.abs(gram - np.eye(8)).max() < 1e-8
