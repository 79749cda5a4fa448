"""The padded patch lattice (meshae.patches.grid): sizes of Table 5.1, rotations, pooling maps."""

from __future__ import annotations

import numpy as np
import pytest

from meshae.patches.grid import (
    HEX_DIRECTIONS,
    hex_norm,
    patch_grid,
    patch_hierarchy,
    ring_position,
)
from meshae.remesh.subdivide import grid_points


def test_level_sizes_of_table_5_1():
    hierarchy = patch_hierarchy(4, 2, 2)
    top, middle, bottom = hierarchy.grids
    assert top.patch_size == 153 and top.n_padded == 267  # the padded input of Table 5.1
    assert hierarchy.sizes == (276, 78, 15)  # full triangle around it, pooled 78, then 15
    assert (middle.level, middle.padding, bottom.level, bottom.padding) == (3, 1, 2, 0)
    assert bottom.n_nodes == bottom.patch_size == 15
    # the hexagdly arrays of the three levels; the 15-node level is the 5x5 array of 800 = 32 x 25
    assert [g.hex_array()[2] for g in hierarchy.grids] == [(23, 23), (12, 12), (5, 5)]


def test_padded_patch_is_the_ps_ring_and_patch_nodes_follow_the_sr_table_order():
    grid = patch_grid(4, 2)
    ij = grid.coords[grid.patch_nodes]
    np.testing.assert_array_equal(ij, grid_points(16))
    outside = grid.coords[grid.in_padded & ~grid.in_patch]
    assert len(outside) == 267 - 153 == (3 * 16 + 6) + (3 * 16 + 12)  # ring 1 and ring 2
    distance = grid.patch_distance
    assert set(np.unique(distance[grid.in_padded])) == {0, 1, 2}
    assert (distance[~grid.in_padded] > 2).all() and (~grid.in_padded).sum() == 9
    # neighbours are the six lattice directions, within the node set
    k = grid.node_of(5, 5)
    np.testing.assert_array_equal(grid.coords[grid.neighbours[k]], np.array([5, 5]) + HEX_DIRECTIONS)


def test_ring_positions_enumerate_every_ring_counter_clockwise():
    for r in range(1, 5):
        ab = np.array([(a, b) for a in range(-r, r + 1) for b in range(-r, r + 1) if hex_norm(a, b) == r])
        radius, position = ring_position(ab[:, 0], ab[:, 1])
        assert (radius == r).all() and sorted(position) == list(range(6 * r))
        order = ab[np.argsort(position)]
        steps = np.diff(np.vstack([order, order[:1]]), axis=0)
        assert (hex_norm(steps[:, 0], steps[:, 1]) == 1).all()  # consecutive points are neighbours
        for d, direction in enumerate(HEX_DIRECTIONS):
            assert ring_position(*(r * direction))[1] == d * r


@pytest.mark.parametrize("level,padding", [(4, 2), (3, 1), (2, 0)])
def test_three_rotations_are_the_identity_and_rotate_the_corners(level, padding):
    grid = patch_grid(level, padding)
    n = grid.side
    once = grid.rotation(1)
    assert sorted(once) == list(range(grid.n_nodes))
    np.testing.assert_array_equal(once[once[once]], np.arange(grid.n_nodes))
    np.testing.assert_array_equal(grid.rotation(2), once[once])
    corner = {name: grid.node_of(*ij) for name, ij in {"c0": (0, 0), "c1": (n, 0), "c2": (0, n)}.items()}
    # the rotated patch has corners (c1, c2, c0)
    assert [once[corner["c0"]], once[corner["c1"]], once[corner["c2"]]] == [corner["c1"], corner["c2"], corner["c0"]]
    # rotations preserve the lattice: neighbours stay neighbours, the padded patch stays the padded patch
    np.testing.assert_array_equal(grid.in_padded[once], grid.in_padded)
    edges = {tuple(e) for e in grid.edges}
    rotated = {tuple(sorted((int(np.flatnonzero(once == a)[0]), int(np.flatnonzero(once == b)[0])))) for a, b in edges}
    assert rotated == edges
    patch = grid.patch_rotation(1)
    np.testing.assert_array_equal(patch[patch[patch]], np.arange(grid.patch_size))


def _linear(grid, a=0.7, b=-1.3, c=0.25, scale=1):
    i, j = scale * grid.coords.T.astype(float)
    return a * i + b * j + c


def test_pooling_is_eq_5_6_inside_and_exact_for_linear_fields():
    hierarchy = patch_hierarchy(4, 2, 2)
    fine, coarse = hierarchy.grids[:2]
    pooling = hierarchy.pooling[0]
    dense = pooling.dense()
    np.testing.assert_allclose(dense.sum(axis=1), 1.0)
    centre = coarse.node_of(2, 2)
    members = np.flatnonzero(dense[centre])
    kept = fine.node_of(4, 4)
    assert set(members) == {kept, *fine.neighbours[kept]}  # the kept vertex and its six neighbours
    np.testing.assert_allclose(dense[centre, members], 1 / 7)
    for level in range(2):
        f, c = hierarchy.grids[level], hierarchy.grids[level + 1]
        field = _linear(f)
        np.testing.assert_allclose(hierarchy.pooling[level](field), _linear(c, scale=2), atol=1e-12)


def test_pooling_then_unpooling_reproduces_a_linear_function():
    hierarchy = patch_hierarchy(4, 2, 2)
    top, middle, bottom = hierarchy.grids
    field = _linear(top)
    # one level: exact on the whole 276-node grid (its coarse level covers it)
    once = hierarchy.unpooling[0](hierarchy.pooling[0](field))
    np.testing.assert_allclose(once, field, atol=1e-12)
    # two levels: exact on the patch (the 1-ring of level 3 is unpooled from the unpadded level 2)
    twice = hierarchy.unpooling[0](hierarchy.unpooling[1](hierarchy.pooling[1](hierarchy.pooling[0](field))))
    np.testing.assert_allclose(twice[top.patch_nodes], field[top.patch_nodes], atol=1e-12)
    unpooled = hierarchy.unpooling[1].dense()
    np.testing.assert_allclose(unpooled.sum(axis=1), 1.0)
    # the 1-ring of level 3 copies its nearest patch nodes (the authors' "identical to inner vertices")
    ring = np.flatnonzero(~middle.in_patch)
    assert ((unpooled[ring] > 0).sum(axis=1) >= 1).all()


def test_unpooling_is_midpoint_subdivision():
    hierarchy = patch_hierarchy(4, 2, 2)
    fine, coarse = hierarchy.grids[:2]
    dense = hierarchy.unpooling[0].dense()
    np.testing.assert_array_equal(dense[fine.node_of(4, 6), coarse.node_of(2, 3)], 1.0)  # kept vertex
    row = dense[fine.node_of(5, 3)]  # midpoint of the diagonal (2, 2)-(3, 1)
    assert row[coarse.node_of(2, 2)] == row[coarse.node_of(3, 1)] == 0.5 and row.sum() == 1.0
