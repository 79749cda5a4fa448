"""SYN (§7.1.4): sizes, split, determinism, eq. (7.1), and the corner bending."""

from __future__ import annotations

import numpy as np
import pytest

from meshae.datasets.syn import TRIANGLE_CORNERS, make_syn, triangle_grid
from meshae.geometry.topology import boundary_edges, euler_characteristic


@pytest.fixture(scope="module")
def syn():
    return make_syn()[0]


def test_sizes_and_split(syn):
    assert syn.name == "syn"
    assert syn.vertices.shape == (625, 153, 3)
    assert syn.faces.shape == (256, 3)
    assert (syn.split.count("train"), syn.split.count("test")) == (569, 56)
    assert set(syn.attributes) == {"alpha", "beta", "gamma"}


def test_mesh_is_a_regular_disc_with_16_boundary_segments_per_side(syn):
    bary, faces = triangle_grid(16)
    assert len(bary) == 17 * 18 // 2 == 153
    np.testing.assert_allclose(bary.sum(1), 1.0)
    assert euler_characteristic(faces) == 1
    assert len(boundary_edges(faces)) == 48
    xy = bary @ TRIANGLE_CORNERS
    e1, e2 = xy[faces[:, 1]] - xy[faces[:, 0]], xy[faces[:, 2]] - xy[faces[:, 0]]
    area = 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    np.testing.assert_allclose(area, np.sqrt(3) / 4 / 256)  # all counter-clockwise and equal


def test_grid_and_gamma_relation(syn):
    alpha, beta, gamma = (np.array(syn.attributes[k]) for k in ("alpha", "beta", "gamma"))
    values = np.linspace(-1, 1, 25)
    np.testing.assert_allclose(np.unique(alpha), values)
    np.testing.assert_allclose(np.unique(beta), values)
    design = np.stack([alpha, beta, np.ones_like(alpha)], 1)
    coef, *_ = np.linalg.lstsq(design, gamma, rcond=None)
    residual = gamma - design @ coef
    assert abs(coef[0] - 0.8) < 0.03 and abs(coef[1] + 0.5) < 0.03 and abs(coef[2]) < 0.02
    assert 0.14 < residual.std() < 0.16


def test_corners_fold_by_the_sign_and_size_of_their_parameter(syn):
    bary, _ = triangle_grid(16)
    corners = [int(np.argmax(bary[:, k])) for k in range(3)]
    params = np.stack([syn.attributes[k] for k in ("alpha", "beta", "gamma")], 1)
    # Tip of a region of depth L rolled on a circle of curvature kappa = p * (pi/2) / L.
    depth = 0.5 * np.sqrt(3) / 2
    kappa = params * (np.pi / 2) / depth
    expected_z = np.where(np.abs(kappa) > 0, (1 - np.cos(kappa * depth)) / np.where(kappa == 0, 1, kappa), 0)
    z_corner = syn.vertices[:, corners, 2]
    np.testing.assert_allclose(z_corner, expected_z, atol=1e-6)  # stored as float32
    nonzero = np.abs(params) > 1e-3
    assert np.all(np.sign(z_corner[nonzero]) == np.sign(params[nonzero]))
    # |p| = 1 turns the tip by 90 degrees: it rises by L * 2/pi and moves in by L (1 - 2/pi).
    flat = np.flatnonzero((np.abs(params[:, 0]) == 1.0))
    np.testing.assert_allclose(np.abs(z_corner[flat, 0]), depth * 2 / np.pi, rtol=1e-6)
    # The centre region (all b_k <= 1/2) never moves.
    centre = np.all(bary <= 0.5, axis=1)
    np.testing.assert_allclose(syn.vertices[:, centre, :2], np.broadcast_to((bary @ TRIANGLE_CORNERS)[centre], (625, centre.sum(), 2)), atol=1e-6)
    np.testing.assert_allclose(syn.vertices[:, centre, 2], 0.0, atol=1e-12)


def test_bending_is_an_isometry(syn):
    """Rolling onto a cylinder keeps lengths on the surface; a mesh edge becomes the chord of
    its arc, shorter by at most a factor sinc = 1 - (kappa l)^2 / 24 + ..."""
    _, faces = triangle_grid(16)
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    lengths = np.linalg.norm(syn.vertices[:, edges[:, 0]] - syn.vertices[:, edges[:, 1]], axis=-1)
    flat_length = 1 / 16
    params = np.stack([syn.attributes[k] for k in ("alpha", "beta", "gamma")], 1)
    kappa_max = np.abs(params).max() * (np.pi / 2) / (0.5 * np.sqrt(3) / 2)
    bound = (kappa_max * flat_length) ** 2 / 24 * 1.01
    assert np.all(lengths <= flat_length * (1 + 1e-6))
    assert np.all(lengths >= flat_length * (1 - bound))
    assert lengths.min() < flat_length * (1 - bound / 4)  # the corners really are curved


def test_shapes_are_nonlinear_in_the_parameters(syn):
    """A linear bending would make the collection exactly rank 3 (PCA with 3 components exact)."""
    centred = syn.vertices.reshape(625, -1) - syn.vertices.reshape(625, -1).mean(0)
    singular = np.linalg.svd(centred, compute_uv=False)
    assert singular[3] / singular[0] > 1e-2


def test_deterministic_by_seed(syn):
    again = make_syn(seed=0)[0]
    np.testing.assert_array_equal(again.vertices, syn.vertices)
    assert again.split == syn.split
    other = make_syn(seed=1)[0]
    assert not np.array_equal(other.attributes["gamma"], syn.attributes["gamma"])
    assert other.split != syn.split


def test_clip_gamma_option():
    unclipped = np.array(make_syn()[0].attributes["gamma"])
    assert np.abs(unclipped).max() > 1.0  # eq. (7.1) leaves [-1, 1] at the grid corners
    clipped = np.array(make_syn(clip_gamma=True)[0].attributes["gamma"])
    assert np.abs(clipped).max() <= 1.0
    np.testing.assert_array_equal(clipped, np.clip(unclipped, -1, 1))
