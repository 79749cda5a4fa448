"""Point-to-point and functional maps (§2.4.1-2.4.2), ZoomOut and unsupervised maps (§4.4):
direction conventions, round trips, input errors, and the map quality on two GALLOP horse frames."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from meshae.correspondence import maps
from meshae.geometry.spectral import project, spectral_basis

# Unsupervised horse frame 0 -> frame 20 (defaults: WKS, k 30 -> 100, ZoomOut step 5 on 2,000
# samples): mean geodesic error / sqrt(area) measured 0.0116 here (500 samples; 0.0110 with 1,000
# in the benchmark, 0.0135 with ZoomOut on all vertices). A map with part of the body swapped
# left/right (the same pipeline without the orientation term) measures 0.035, the descriptor
# map before ZoomOut 0.047: 0.025 (about twice the measured value) separates them.
UNSUPERVISED_HORSE_ERROR = 0.025


def bumpy_sphere(subdivisions: int = 3, radius: float = 2.5, seed: int = 0):
    """Icosphere with smooth random bumps: no symmetry, so its Laplace spectrum is simple."""
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions, radius=1.0)
    vertices = np.asarray(sphere.vertices)
    directions = np.random.default_rng(seed).normal(size=(4, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    bumps = sum(0.25 * np.exp(4.0 * (vertices @ d - 1.0)) for d in directions)
    return radius * vertices * (1.0 + bumps)[:, None], np.asarray(sphere.faces)


def permuted(vertices, faces, seed: int = 1):
    """The same mesh with vertices renumbered: ``V2[j] = V1[perm[j]]``, so ``p2p_12 = perm``."""
    perm = np.random.default_rng(seed).permutation(vertices.shape[0])
    inverse = np.argsort(perm)
    return vertices[perm], inverse[faces], perm


@pytest.fixture(scope="module")
def bumpy():
    vertices, faces = bumpy_sphere()
    return vertices, faces, spectral_basis(vertices, faces, 30)


@pytest.fixture(scope="module")
def horse(shared_data):
    with np.load(shared_data / "gallop" / "irregular" / "horse_gallop.npz") as data:
        return data["vertices"].astype(np.float64), data["faces"].astype(np.int64)


# --------------------------------------------------------------------------- conventions


def test_identity_round_trip_is_identity(bumpy):
    vertices, faces, basis = bumpy  # area ~ 80: the bases are rescaled to unit area inside
    identity = np.arange(vertices.shape[0])
    fmap = maps.p2p_to_fmap(basis, basis, identity)
    np.testing.assert_allclose(fmap, np.eye(30), atol=1e-10)
    np.testing.assert_array_equal(maps.fmap_to_p2p(fmap, basis, basis), identity)


def test_permuted_mesh_direction_convention(bumpy):
    """p2p_12[j] = vertex of mesh 1 matched to vertex j of mesh 2; C_12 maps functions 1 -> 2."""
    vertices, faces, basis_1 = bumpy
    vertices_2, faces_2, p2p_12 = permuted(vertices, faces)
    basis_2 = spectral_basis(vertices_2, faces_2, 30)
    fmap_12 = maps.p2p_to_fmap(basis_1, basis_2, p2p_12)
    # same shape, simple spectrum: C is diagonal with the eigenvector signs
    np.testing.assert_allclose(np.abs(fmap_12), np.eye(30), atol=1e-6)
    # transferring a function: coefficients of f_1 mapped by C_12 = coefficients of f_1[p2p_12]
    function_1 = basis_1.evecs[:, :30] @ np.linspace(1.0, 0.1, 30)
    coefficients_2 = project(maps.normalize_basis(basis_2), function_1[p2p_12])
    np.testing.assert_allclose(fmap_12 @ project(maps.normalize_basis(basis_1), function_1), coefficients_2, atol=1e-8)
    np.testing.assert_array_equal(maps.fmap_to_p2p(fmap_12, basis_1, basis_2), p2p_12)
    # the reverse direction is the inverse permutation
    np.testing.assert_array_equal(maps.fmap_to_p2p(fmap_12.T, basis_2, basis_1), np.argsort(p2p_12))


def test_fmap_sizes_and_truncation(bumpy):
    _, _, basis = bumpy
    identity = np.arange(basis.evecs.shape[0])
    fmap = maps.p2p_to_fmap(basis, basis, identity, k_source=12, k_target=8)
    assert fmap.shape == (8, 12)
    np.testing.assert_allclose(fmap, maps.p2p_to_fmap(basis, basis, identity)[:8, :12], atol=1e-12)


def test_normalize_basis_is_the_unit_area_basis(bumpy):
    vertices, faces, basis = bumpy
    unit = maps.normalize_basis(basis)
    scale = 1.0 / np.sqrt(basis.mass.sum())
    direct = spectral_basis(vertices * scale, faces, 30)
    np.testing.assert_allclose(unit.evals, direct.evals, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(np.abs(unit.evecs.T @ (direct.mass[:, None] * direct.evecs)), np.eye(30), atol=1e-6)
    assert maps.normalize_basis(unit) is unit


def test_nearest_neighbors_backends_agree():
    rng = np.random.default_rng(0)
    for dim in (3, maps.KDTREE_MAX_DIM + 10):
        reference, queries = rng.normal(size=(500, dim)), rng.normal(size=(300, dim))
        expected = np.argmin(((queries[:, None] - reference[None]) ** 2).sum(-1), axis=1)
        np.testing.assert_array_equal(maps.nearest_neighbors(reference, queries), expected)


def test_closed_form_solves_eq_4_1(bumpy):
    """The closed form has zero gradient of ||C A_s - A_t||^2 + w ||C L_s - L_t C||^2."""
    vertices, faces, basis = bumpy
    vertices_2, faces_2, perm = permuted(vertices, faces)
    basis_2 = spectral_basis(vertices_2, faces_2, 30)
    descr = np.column_stack([basis.evecs[:, 1:6] ** 2, vertices[:, 2]])
    weights = maps.FmapWeights(lap=1e-3)
    fmap = maps.descriptor_fmap(basis, basis_2, descr, descr[perm], k=20, weights=weights, method="closed_form")
    unit_1, unit_2 = maps.normalize_basis(basis), maps.normalize_basis(basis_2)
    a_1 = maps._descriptor_coefficients(unit_1, descr, 20)
    a_2 = maps._descriptor_coefficients(unit_2, descr[perm], 20)
    lam_1, lam_2 = np.diag(unit_1.evals[:20]), np.diag(unit_2.evals[:20])
    commutator = fmap @ lam_1 - lam_2 @ fmap
    gradient = (fmap @ a_1 - a_2) @ a_1.T + 1e-3 * (commutator @ lam_1 - lam_2 @ commutator)
    assert np.abs(gradient).max() < 1e-10 * max(1.0, np.abs(a_2 @ a_1.T).max())


# --------------------------------------------------------------------------- input errors


def test_bad_inputs_raise_clear_errors(bumpy):
    vertices, faces, basis = bumpy
    n = vertices.shape[0]
    with pytest.raises(ValueError, match="one entry per target vertex"):
        maps.p2p_to_fmap(basis, basis, np.arange(n - 1))
    with pytest.raises(ValueError, match="integer"):
        maps.p2p_to_fmap(basis, basis, np.arange(n, dtype=float))
    with pytest.raises(IndexError, match="outside"):
        maps.p2p_to_fmap(basis, basis, np.full(n, n))
    with pytest.raises(ValueError, match="k_source"):
        maps.p2p_to_fmap(basis, basis, np.arange(n), k_source=31)
    with pytest.raises(ValueError, match="eigenvectors"):
        maps.fmap_to_p2p(np.eye(40), basis, basis)
    with pytest.raises(ValueError, match="k_final"):
        maps.zoomout(np.eye(10), basis, basis, k_final=40)
    with pytest.raises(ValueError, match="orientation term needs the meshes"):
        maps.descriptor_fmap(basis, basis, vertices, vertices, k=10)
    with pytest.raises(ValueError, match="unknown method"):
        maps.descriptor_fmap(basis, basis, vertices, vertices, k=10, method="magic")
    with pytest.raises(TypeError, match="SpectralBasis"):
        maps.normalize_basis(np.eye(3))


def test_zoomout_keeps_a_perfect_map(bumpy):
    vertices, faces, basis = bumpy
    vertices_2, faces_2, perm = permuted(vertices, faces)
    basis_2 = spectral_basis(vertices_2, faces_2, 30)
    start = maps.p2p_to_fmap(basis, basis_2, perm, k_source=10, k_target=10)
    refined = maps.zoomout(start, basis, basis_2, k_final=30, step=4)
    assert refined.shape == (30, 30)
    np.testing.assert_array_equal(maps.fmap_to_p2p(refined, basis, basis_2), perm)


def bent(vertices: np.ndarray, twist: float = 0.35) -> np.ndarray:
    """The mesh twisted about z by ``twist * z`` radians: a smooth non-rigid pose change that keeps
    the vertex order (true map: identity)."""
    angle = twist * vertices[:, 2]
    cos, sin = np.cos(angle), np.sin(angle)
    return np.stack([vertices[:, 0] * cos - vertices[:, 1] * sin,
                     vertices[:, 0] * sin + vertices[:, 1] * cos, vertices[:, 2]], axis=1)


def test_deformation_refinement_keeps_an_exact_map(bumpy):
    vertices, faces, basis = bumpy
    vertices_2, faces_2, perm = permuted(vertices, faces)
    basis_2 = spectral_basis(vertices_2, faces_2, 30)
    fmap = maps.p2p_to_fmap(basis, basis_2, perm)
    refined = maps.deformation_refined_p2p(perm, fmap, vertices, vertices_2, basis, basis_2, k_smooth=10, iterations=2)
    np.testing.assert_array_equal(refined, perm)
    result = maps.unsupervised_p2p_map(vertices, faces, vertices_2, faces_2, k_init=10, k_final=30,
                                       init="extrinsic", zoomout_samples=None, deform_k=10)
    np.testing.assert_array_equal(result.p2p, perm)


def test_the_zoomout_samples_follow_sample_seed(bumpy, monkeypatch):
    """Both meshes' farthest-point samples start from the vertex ``sample_seed`` draws (default 0,
    the maps cached before the option existed), and on 200 of 642 vertices the map depends on it."""
    vertices, faces, _ = bumpy
    vertices_2, faces_2, perm = permuted(vertices, faces)
    sampling, seeds = maps.farthest_point_sampling, []

    def spy(points, n_samples, seed=0):
        seeds.append(seed)
        return sampling(points, n_samples, seed=seed)

    monkeypatch.setattr(maps, "farthest_point_sampling", spy)
    found = [maps.unsupervised_p2p_map(vertices, faces, vertices_2, faces_2, k_init=10, k_final=30, init="extrinsic",
                                       zoomout_samples=200, sample_seed=seed).p2p for seed in (0, 7)]
    assert seeds == [0, 0, 7, 7]
    assert min((p2p == perm).mean() for p2p in found) > 0.9  # measured 0.970 and 0.936
    assert (found[0] != found[1]).mean() > 0.02  # measured 0.093: the seed is not a no-op
    assert not np.array_equal(sampling(vertices, 200, seed=0), sampling(vertices, 200, seed=7))


def test_deformation_refinement_resolves_the_spectral_ties():
    """Bumpy sphere (2,562 vertices) -> its twisted copy, the p2p map recovered from the TRUE
    functional map at k = 60: nearest neighbours in the spectral embedding alone miss 19.5 % of
    the vertices (mean geodesic error 0.0035 of sqrt(area)); with the positions of the deformed
    target (k_smooth 20) 11.9 % (0.0022), measured."""
    vertices, faces = bumpy_sphere(subdivisions=4)
    source, basis_source = maps.unit_area_basis(vertices, faces, 60)
    target, basis_target = maps.unit_area_basis(bent(vertices), faces, 60)
    identity = np.arange(vertices.shape[0])
    fmap = maps.p2p_to_fmap(basis_source, basis_target, identity)
    spectral = maps.fmap_to_p2p(fmap, basis_source, basis_target)
    refined = maps.deformation_refined_p2p(spectral, fmap, source, target, basis_source, basis_target, k_smooth=20)
    error_spectral = maps.geodesic_map_error(source, faces, spectral, identity, n_samples=None)
    error_refined = maps.geodesic_map_error(source, faces, refined, identity, n_samples=None)
    assert (spectral != identity).mean() > 0.15  # the case is not trivial
    assert error_refined < 0.75 * error_spectral
    assert (refined != identity).mean() < 0.75 * (spectral != identity).mean()


def test_deformation_refinement_bad_inputs(bumpy):
    vertices, faces, basis = bumpy
    identity = np.arange(vertices.shape[0])
    fmap = maps.p2p_to_fmap(basis, basis, identity)
    with pytest.raises(ValueError, match="vertices_target must be"):
        maps.deformation_refined_p2p(identity, fmap, vertices, vertices[:-1], basis, basis)
    with pytest.raises(ValueError, match="k_smooth must be in 1..30"):
        maps.deformation_refined_p2p(identity, fmap, vertices, vertices, basis, basis, k_smooth=31)
    with pytest.raises(ValueError, match="weight > 0"):
        maps.deformation_refined_p2p(identity, fmap, vertices, vertices, basis, basis, k_smooth=10, weight=0.0)
    with pytest.raises(ValueError, match="one entry per target vertex"):
        maps.deformation_refined_p2p(identity[:-1], fmap, vertices, vertices, basis, basis)


# --------------------------------------------------------------------------- real data


@pytest.mark.shared_data
def test_horse_frames_fmap_is_diagonally_dominant(horse):
    """Frames 0 and 20 in vertex correspondence: C_0,20 concentrates on its diagonal (measured:
    |diag| 0.99-1.0 for the first 8 eigenfunctions; 95 % of the energy within one off-diagonal;
    higher eigenfunctions with close eigenvalues mix, so the diagonal alone holds 73 %)."""
    vertices, faces = horse
    basis_0, basis_20 = spectral_basis(vertices[0], faces, 20), spectral_basis(vertices[20], faces, 20)
    fmap = maps.p2p_to_fmap(basis_0, basis_20, np.arange(vertices.shape[1]))
    rows, cols = np.indices(fmap.shape)
    energy = np.square(fmap)
    assert np.abs(np.diag(fmap))[:8].min() > 0.95
    assert np.all(np.abs(np.diag(fmap))[:10] == np.abs(fmap[:10]).max(axis=1))  # row-dominant diagonal
    assert energy[np.abs(rows - cols) <= 1].sum() / energy.sum() > 0.9
    assert energy[rows == cols].sum() / energy.sum() > 0.6


@pytest.mark.slow
@pytest.mark.shared_data
def test_unsupervised_horse_map_geodesic_error(horse):
    vertices, faces = horse
    result = maps.unsupervised_p2p_map(vertices[0], faces, vertices[20], faces)
    n = vertices.shape[1]
    assert result.p2p.shape == (n,) and result.fmap.shape == (100, 100) and result.fmap_init.shape == (30, 30)
    identity = np.arange(n)
    source = vertices[0]  # the error is measured on the mesh the map points into
    assert maps.geodesic_map_error(source, faces, identity, identity) == 0.0
    error = maps.geodesic_map_error(source, faces, result.p2p, identity, n_samples=500)
    initial = maps.fmap_to_p2p(result.fmap_init, result.basis_source, result.basis_target)
    error_initial = maps.geodesic_map_error(source, faces, initial, identity, n_samples=500)
    print(f"unsupervised horse 0 -> 20: geodesic error {error:.4f} (before ZoomOut {error_initial:.4f})")
    assert error < UNSUPERVISED_HORSE_ERROR
    assert error < error_initial  # ZoomOut refines
    # the error is scale free: the same map on the mesh scaled by 3 gives the same number
    scaled = maps.geodesic_map_error(3.0 * source, faces, result.p2p, identity, n_samples=500)
    assert scaled == pytest.approx(error, rel=1e-6)
    # the deformation refinement (50 eigenfunctions, weight 1) after ZoomOut: measured 0.0073 (0.63 x)
    deformed = maps.unsupervised_p2p_map(vertices[0], faces, vertices[20], faces, deform_k=50)
    error_deformed = maps.geodesic_map_error(source, faces, deformed.p2p, identity, n_samples=500)
    print(f"  + deformation refinement: {error_deformed:.4f}")
    assert error_deformed < 0.8 * error
    np.testing.assert_allclose(deformed.fmap, maps.p2p_to_fmap(deformed.basis_source, deformed.basis_target, deformed.p2p))


def test_extrinsic_map_without_refinement(bumpy):
    vertices, faces, _ = bumpy
    vertices_2, faces_2, perm = permuted(vertices, faces)
    np.testing.assert_array_equal(maps.extrinsic_p2p(vertices, vertices_2), perm)
    result = maps.unsupervised_p2p_map(vertices, faces, 0.5 * vertices_2, faces_2, k_init=10, k_final=30,
                                       init="extrinsic", refine=False)
    np.testing.assert_array_equal(result.p2p, perm)  # unit-area normalization removes the scale
    assert result.fmap.shape == (30, 30) and result.fmap_init.shape == (10, 10)
    np.testing.assert_allclose(np.abs(result.fmap), np.eye(30), atol=1e-6)
    refined = maps.unsupervised_p2p_map(vertices, faces, vertices_2, faces_2, k_init=10, k_final=30,
                                        init="extrinsic", zoomout_samples=None)
    np.testing.assert_array_equal(refined.p2p, perm)
    with pytest.raises(ValueError, match="unknown init"):
        maps.unsupervised_p2p_map(vertices, faces, vertices_2, faces_2, k_final=30, init="guess")


def test_xyz_descriptors_are_validated(bumpy):
    vertices, faces, _ = bumpy
    with pytest.raises(ValueError, match="xyz_descriptors must be >= 0"):
        maps.unsupervised_p2p_map(vertices, faces, vertices, faces, k_init=10, k_final=30, xyz_descriptors=-1)
    with pytest.raises(ValueError, match="needs init='descriptors'"):
        maps.unsupervised_p2p_map(vertices, faces, vertices, faces, k_init=10, k_final=30, init="extrinsic",
                                  xyz_descriptors=5)
    with pytest.raises(ValueError, match="reverse_zoomout needs refine=True"):
        maps.unsupervised_p2p_map(vertices, faces, vertices, faces, k_init=10, k_final=30, refine=False,
                                  reverse_zoomout=True)


def test_the_reversed_zoomout_recovers_a_permutation(bumpy):
    """The reversed ZoomOut, transposed back, is a map in the forward direction: between a mesh and
    its renumbered copy it recovers the numbering from the descriptors, as the forward one does."""
    vertices, faces, _ = bumpy
    vertices_2, faces_2, perm = permuted(vertices, faces)
    for reverse in (False, True):
        result = maps.unsupervised_p2p_map(vertices, faces, vertices_2, faces_2, k_init=10, k_final=30,
                                           zoomout_samples=None, reverse_zoomout=reverse, cache=False)
        assert np.mean(result.p2p == perm) > 0.99, reverse


@pytest.mark.slow
@pytest.mark.shared_data
def test_the_coordinates_among_the_descriptors_stop_the_camels_leg_swaps(shared_data):
    """GALLOP camel frame 0 -> 20: the intrinsic descriptors (WKS + orientation term) swap legs
    (measured geodesic error 0.156, the wrong vertices on the legs); the unit-area coordinates
    appended five times bring the map to 0.018, the spectral recovery's own floor (the true map
    at 100 eigenvectors, recovered by nearest neighbours: 0.016)."""
    with np.load(shared_data / "gallop" / "irregular" / "camel_gallop_derived.npz") as data:
        vertices, faces = data["vertices"].astype(np.float64), data["faces"].astype(np.int64)
    identity = np.arange(vertices.shape[1])
    errors = [maps.geodesic_map_error(vertices[0], faces, maps.unsupervised_p2p_map(
        vertices[0], faces, vertices[20], faces, xyz_descriptors=copies, cache=False).p2p, identity, n_samples=500)
        for copies in (0, 5)]
    print(f"camel 0 -> 20: geodesic error {errors[0]:.4f} intrinsic, {errors[1]:.4f} with the coordinates")
    assert errors[0] > 0.1
    assert errors[1] < 0.03


@pytest.mark.slow
@pytest.mark.shared_data
def test_the_reversed_zoomout_mends_the_camels_stuck_frames(shared_data):
    """GALLOP camel frame 4 -> template (frame 0), coordinates among the descriptors: the forward
    ZoomOut stays at a geodesic error of 0.084 (measured), the template -> frame ZoomOut transposed
    back reaches 0.020, the floor of the spectral recovery."""
    with np.load(shared_data / "gallop" / "irregular" / "camel_gallop_derived.npz") as data:
        vertices, faces = data["vertices"].astype(np.float64), data["faces"].astype(np.int64)
    identity = np.arange(vertices.shape[1])
    errors = [maps.geodesic_map_error(vertices[0], faces, maps.unsupervised_p2p_map(
        vertices[4], faces, vertices[0], faces, xyz_descriptors=5, reverse_zoomout=reverse, cache=False).p2p,
        identity, n_samples=500) for reverse in (False, True)]
    print(f"camel 4 -> 0: geodesic error {errors[0]:.4f} forward ZoomOut, {errors[1]:.4f} reversed")
    assert errors[0] > 0.06
    assert errors[1] < 0.03
