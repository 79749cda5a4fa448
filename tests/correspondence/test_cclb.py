"""Functional map networks, the consistent latent basis (eq. 2.10), the CCLB (Algorithm 1) and
the spectral mesh pooling (§5.3.1, eqs. 5.15-5.16, Lemma 1; Fig. 2.6 reconstructions)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import trimesh

from meshae.correspondence import (
    FunctionalMapNetwork,
    SpectralPooling,
    canonical_consistent_latent_basis,
    consistency_residual,
    consistent_latent_basis,
    latent_energy,
    normalize_basis,
    p2p_to_fmap,
    unsupervised_p2p_map,
)
from meshae.correspondence import network as network_module
from meshae.correspondence import pooling as pooling_module
from meshae.geometry.spectral import SpectralBasis, spectral_basis

HORSE_FRAMES = (0, 12, 24, 36)


def relative_error(reconstruction: np.ndarray, vertices: np.ndarray) -> float:
    """``||V_rec - V|| / ||V - mean(V)||`` (Frobenius)."""
    return float(np.linalg.norm(reconstruction - vertices) / np.linalg.norm(vertices - vertices.mean(0)))


@pytest.fixture(scope="module")
def horse(shared_data):
    with np.load(shared_data / "gallop" / "irregular" / "horse_gallop.npz") as data:
        return data["vertices"].astype(np.float64), data["faces"].astype(np.int64)


@pytest.fixture(scope="module")
def horse_network(horse):
    """Four horse frames, one connectivity, identity maps, fully connected; k = 30."""
    vertices, faces = horse
    bases = [spectral_basis(vertices[frame], faces, 30) for frame in HORSE_FRAMES]
    return FunctionalMapNetwork.from_vertex_correspondence(bases, names=[f"horse{f}" for f in HORSE_FRAMES])


def small_meshes():
    """Three meshes of different connectivity and area: icospheres of 2 and 3 subdivisions,
    one stretched into an ellipsoid, one with a bump (non-uniform vertex areas)."""
    meshes = []
    for subdivisions, scale in ((2, (0.3, 0.3, 0.3)), (3, (2.0, 1.0, 0.5)), (3, (1.0, 1.0, 1.0))):
        sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
        vertices = np.asarray(sphere.vertices) * scale
        meshes.append((vertices, np.asarray(sphere.faces)))
    vertices, faces = meshes[2]
    meshes[2] = (vertices * (1.0 + 0.8 * np.exp(4.0 * (vertices[:, :1] - 1.0))), faces)
    return meshes


# --------------------------------------------------------------------------- the network


@pytest.mark.shared_data
def test_disconnected_network_is_refused(horse_network):
    bases = horse_network.bases[:3]
    network = FunctionalMapNetwork(bases, names=["a", "b", "c"])
    identity = np.arange(bases[0].evecs.shape[0])
    network.add_p2p_edge(0, 1, identity, identity)
    with pytest.raises(ValueError, match=r"not connected: 2 components \[\['a', 'b'\], \['c'\]\]"):
        consistent_latent_basis(network, 10, 5)
    with pytest.raises(ValueError, match="no reverse map"):
        FunctionalMapNetwork.from_p2p(bases, {(0, 1): identity})
    with pytest.raises(ValueError, match="k2 <= k1"):
        consistent_latent_basis(horse_network, 5, 10)
    with pytest.raises(ValueError, match="k1 must be in"):
        consistent_latent_basis(horse_network, 31, 10)
    with pytest.raises(ValueError, match="self-edges"):
        network.add_edge(1, 1, np.eye(3), np.eye(3))
    with pytest.raises(KeyError, match="no edge"):
        network.fmap(0, 2)


@pytest.mark.shared_data
def test_network_stores_both_directions(horse_network):
    assert horse_network.edges == [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
    assert len(horse_network.directed_edges()) == 12
    identity = np.arange(horse_network.bases[0].evecs.shape[0])
    expected = p2p_to_fmap(horse_network.bases[2], horse_network.bases[1], identity)
    np.testing.assert_allclose(horse_network.fmap(2, 1), expected)


# --------------------------------------------------------------------------- eq. (2.10), Algorithm 1


@pytest.mark.shared_data
def test_consistent_latent_basis_on_shapes_in_correspondence(horse_network):
    k1, k2 = 25, 20
    latent = consistent_latent_basis(horse_network, k1, k2)
    assert [y.shape for y in latent] == [(k1, k2)] * 4
    np.testing.assert_allclose(sum(y.T @ y for y in latent), np.eye(k2), atol=1e-12)
    residual = consistency_residual(horse_network, latent)
    assert residual < 1e-3  # measured 1.3e-4 (maps truncated to k1 are not exactly cycle consistent)
    for i, j in horse_network.directed_edges():
        fmap = horse_network.fmap(i, j)[:k1, :k1]
        assert np.linalg.norm(fmap @ latent[i] - latent[j]) < 1e-3 * np.linalg.norm(latent[j])


@pytest.mark.shared_data
def test_sparse_solver_matches_the_dense_one(horse_network, monkeypatch):
    k1, k2 = 25, 20
    dense = np.concatenate(consistent_latent_basis(horse_network, k1, k2))
    monkeypatch.setattr(network_module, "DENSE_EIGH_LIMIT", 0)  # force eigsh
    sparse = np.concatenate(consistent_latent_basis(horse_network, k1, k2))
    matrix = network_module.consistency_matrix(horse_network, k1)
    assert sp.issparse(matrix) and matrix.shape == (100, 100)
    objective = [np.trace(y.T @ (matrix @ y)) for y in (dense, sparse)]
    assert objective[1] == pytest.approx(objective[0], rel=1e-6)
    np.testing.assert_allclose(sparse @ sparse.T, dense @ dense.T, atol=1e-6)  # same subspace


@pytest.mark.shared_data
def test_algorithm_1_diagonalizes_the_latent_energy(horse_network):
    for scale in ("sum", "mean"):
        cclb = canonical_consistent_latent_basis(horse_network, k2=20, scale=scale)
        assert [y.shape for y in cclb.Y] == [(25, 20)] * 4  # default k1 = k2 + 5
        energy = latent_energy(horse_network, cclb.Y)
        off_diagonal = energy - np.diag(np.diag(energy))
        assert np.abs(off_diagonal).max() / np.abs(np.diag(energy)).max() < 1e-10  # measured ~5e-15
        assert np.all(np.diff(cclb.evals) >= 0) and cclb.evals[0] == pytest.approx(0.0, abs=1e-8)
        factor = 4.0 if scale == "mean" else 1.0  # mean_i Y~^T Y~ = I  vs  sum_i Y~^T Y~ = I
        np.testing.assert_allclose(sum(y.T @ y for y in cclb.Y), factor * np.eye(20), atol=1e-10)
        np.testing.assert_allclose(np.diag(energy), factor * cclb.evals, rtol=1e-10, atol=1e-10)


@pytest.mark.shared_data
def test_cclb_is_reproducible_and_independent_of_eigenvector_signs(horse_network):
    first = canonical_consistent_latent_basis(horse_network, k2=10)
    again = canonical_consistent_latent_basis(horse_network, k2=10)
    for y, z in zip(first.Y, again.Y):
        np.testing.assert_array_equal(y, z)
    # flip the signs of some eigenvectors of every shape: the latent eigenfunctions Phi_i Y~_i stay
    rng = np.random.default_rng(3)
    flipped = [
        SpectralBasis(b.evals, b.evecs * rng.choice([-1.0, 1.0], size=b.k), b.mass) for b in horse_network.bases
    ]
    network = FunctionalMapNetwork.from_vertex_correspondence(flipped)
    other = canonical_consistent_latent_basis(network, k2=10)
    for i in range(4):
        np.testing.assert_allclose(
            other.latent_eigenbasis(network, i), first.latent_eigenbasis(horse_network, i), atol=1e-8
        )
    # the constant latent function comes out +1 on the reference shape
    np.testing.assert_allclose(first.latent_eigenbasis(horse_network, 0)[:, 0], 1.0, atol=1e-6)


# --------------------------------------------------------------------------- pooling, Lemma 1


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_lemma_1_pooling_is_the_area_weighted_mean(sign):
    """k1 = k2 = 1: P_i F = mean(F) weighted by the mass (vertex areas) for every shape, one sign
    for all shapes, and U_t = 1 (Lemma 1, with the mass inner product: the area-weighted mean)."""
    meshes = small_meshes()
    bases = [spectral_basis(v, f, 1) for v, f in meshes]
    bases[1] = SpectralBasis(bases[1].evals, sign * bases[1].evecs, bases[1].mass)  # eigsh's sign is arbitrary
    rng = np.random.default_rng(0)
    sizes = [v.shape[0] for v, _ in meshes]
    # any p2p maps give the same 1 x 1 functional maps (+-1); a chain 0-1-2 is connected
    maps = {(i, j): rng.integers(0, sizes[i], sizes[j]) for i, j in ((0, 1), (1, 0), (1, 2), (2, 1))}
    network = FunctionalMapNetwork.from_p2p(bases, maps)
    cclb = canonical_consistent_latent_basis(network, k1=1, k2=1)
    pooling = SpectralPooling.from_cclb(network, cclb)
    for i, (vertices, _) in enumerate(meshes):
        assert pooling.pooling[i].shape == (1, sizes[i]) and pooling.pooling[i].dtype == np.float64
        weights = bases[i].mass / bases[i].mass.sum()
        features = np.column_stack([vertices, np.sin(3 * vertices[:, 0])])
        np.testing.assert_allclose(pooling.pool(i, features)[0], weights @ features, atol=1e-10)
        np.testing.assert_allclose(pooling.unpooling[i], 1.0, atol=1e-10)
        np.testing.assert_allclose(np.abs(cclb.Y[i]), 1.0, atol=1e-12)
    # it is the area-weighted mean, not the uniform vertex mean, on the bumped sphere
    features = meshes[2][0]
    assert np.abs(pooling.pool(2, features)[0] - features.mean(0)).max() > 1e-3


@pytest.mark.shared_data
def test_test_mesh_pooling_through_the_template(horse, horse_network):
    """An unseen frame pooled by Y~_t^dagger C_it Phi_i^dagger (end of §5.3.2) matches the template's
    own pooling of the same coordinates (the frames are in correspondence)."""
    vertices, faces = horse
    network = FunctionalMapNetwork.from_vertex_correspondence(horse_network.bases[:3])
    cclb = canonical_consistent_latent_basis(network, k2=20)
    pooling = SpectralPooling.from_cclb(network, cclb)
    unseen = spectral_basis(vertices[36], faces, 30)
    identity = np.arange(vertices.shape[1])
    fmap_it = p2p_to_fmap(unseen, network.bases[0], identity, k_source=25, k_target=25)
    matrix = pooling_module.unseen_pooling_matrix(fmap_it, cclb.Y[0], unseen)
    assert matrix.shape == (20, vertices.shape[1])
    pooled = matrix @ vertices[36]
    template = pooling.pool(0, vertices[36])
    assert np.linalg.norm(pooled - template) < 5e-3 * np.linalg.norm(template)  # measured 5e-4
    assert relative_error(pooling.unpool(0, pooled), vertices[36]) < 0.15  # measured 0.099
    with pytest.raises(ValueError, match="rows of Y"):
        pooling_module.unseen_pooling_matrix(fmap_it[:20], cclb.Y[0], unseen)


# --------------------------------------------------------------------------- Fig. 2.6


@pytest.mark.slow
@pytest.mark.shared_data
def test_fig_2_6_reconstruction_improves_with_k2(horse):
    """Two horse frames linked by *unsupervised* maps (both directions), k1 = k2 + 5: the CCLB
    reconstruction Phi_i Y~_i Y~_i^dagger Phi_i^dagger V improves with k2 and reaches the spectral
    reconstruction's quality at k2 = 50 (measured 0.0445 vs 0.0437), as the thesis observes."""
    vertices, faces = horse
    forward = unsupervised_p2p_map(vertices[0], faces, vertices[20], faces)
    backward = unsupervised_p2p_map(vertices[20], faces, vertices[0], faces)
    network = FunctionalMapNetwork.from_p2p(
        [forward.basis_source, forward.basis_target], {(0, 1): forward.p2p, (1, 0): backward.p2p}
    )
    errors = []
    for k2 in (5, 10, 20, 50):
        pooling = SpectralPooling.from_cclb(network, canonical_consistent_latent_basis(network, k2=k2))
        errors.append([relative_error(pooling.reconstruct(i, vertices[f]), vertices[f]) for i, f in enumerate((0, 20))])
    errors = np.array(errors)  # measured [[0.45 0.42] [0.31 0.27] [0.11 0.12] [0.045 0.050]]
    print("Fig 2.6 horse frames 0/20, k2 = 5, 10, 20, 50:", np.round(errors, 4).tolist())
    assert np.all(np.diff(errors, axis=0) < 0)
    basis = normalize_basis(forward.basis_source)
    phi = basis.evecs[:, :50]
    spectral = relative_error(phi @ (phi.T @ (basis.mass[:, None] * vertices[0])), vertices[0])
    assert errors[-1, 0] < 1.25 * spectral


def test_a_single_shape_gets_its_first_eigenfunctions_as_cclb():
    """Eq. (2.10) cannot choose between equally consistent subspaces (one shape: W = 0); the
    frequency term picks the lowest ones, so the CCLB of one mesh is its first k2 eigenfunctions."""
    import trimesh

    from meshae.correspondence.network import FunctionalMapNetwork, canonical_consistent_latent_basis
    from meshae.geometry.spectral import spectral_basis

    mesh = trimesh.creation.icosphere(subdivisions=2)
    vertices = np.asarray(mesh.vertices) * np.array([1.0, 0.7, 0.5])
    basis = spectral_basis(vertices, np.asarray(mesh.faces), 12, cache=False)
    cclb = canonical_consistent_latent_basis(FunctionalMapNetwork([basis]), k1=9, k2=4)
    np.testing.assert_allclose(np.abs(cclb.Y[0]), np.eye(9)[:, :4], atol=1e-6)
    np.testing.assert_allclose(cclb.evals, np.maximum(FunctionalMapNetwork([basis]).bases[0].evals[:4], 0), rtol=1e-6, atol=1e-9)


def test_map_settings_added_later_keep_the_cached_maps_keys():
    """The deformation refinement's settings and the samples' seed enter the maps' cache keys only
    when set: maps cached before them (keys of the original nine settings) are found again."""
    from meshae.utils.cache import content_hash
    from meshae.correspondence.collection import CollectionShape, template_map_key

    mesh = trimesh.creation.icosphere(subdivisions=1)
    vertices, faces = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    shape = CollectionShape("a", vertices, faces, spectral_basis(vertices, faces, 6, cache=False))
    original = {"k_init": 30, "k_final": 100, "descriptors": "wks", "n_descr": 100, "descr_step": 5,
                "zoomout_step": 5, "zoomout_samples": 2000, "init": "descriptors", "refine": True, "version": 1}
    key = content_hash(vertices, faces, vertices, faces, params=original)
    assert template_map_key(shape, shape) == key
    assert template_map_key(shape, shape, {"deform_k": None, "deform_weight": 1.0, "deform_iterations": 1,
                                           "sample_seed": 0, "xyz_descriptors": 0,
                                           "reverse_zoomout": False}) == key
    assert template_map_key(shape, shape, {"sample_seed": 1}) != key
    assert template_map_key(shape, shape, {"xyz_descriptors": 5}) != key
    assert template_map_key(shape, shape, {"reverse_zoomout": True}) != key
    assert template_map_key(shape, shape, {"deform_k": 50}) != key
    assert template_map_key(shape, shape, {"deform_k": 50}) != template_map_key(shape, shape, {"deform_k": 50, "deform_weight": 2.0})
