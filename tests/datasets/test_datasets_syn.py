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


def test_corners_move_by_the_sign_of_their_parameter(syn):
    bary, _ = triangle_grid(16)
    corners = [int(np.argmax(bary[:, k])) for k in range(3)]
    params = np.stack([syn.attributes[k] for k in ("alpha", "beta", "gamma")], 1)
    z_corner = syn.vertices[:, corners, 2]
    np.testing.assert_allclose(z_corner, 0.5 * params, atol=1e-6)  # z = h * p_k at corner k
    nonzero = np.abs(params) > 1e-3
    assert np.all(np.sign(z_corner[nonzero]) == np.sign(params[nonzero]))
    # x, y never move: bending is out of plane.
    np.testing.assert_allclose(syn.vertices[:, :, :2], np.broadcast_to(bary @ TRIANGLE_CORNERS, (625, 153, 2)), atol=1e-6)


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
