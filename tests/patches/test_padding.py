"""Padding of SR patches (Algorithm 2, meshae.patches.padding)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
import torch
from patch_meshes import double_cone, icosahedron, planar_grid

from meshae.patches import pad_patches, padding_tensors, patch_padding
from meshae.remesh.subdivide import grid_index, subdivide


@pytest.fixture(scope="module")
def plane():
    """Level-4 SR mesh of a flat lattice patch: interior corners of degree 6, a shape boundary."""
    vertices, faces = planar_grid(6)
    sr = subdivide(vertices, faces, 4)
    return sr, patch_padding(sr.patch_vertices, 4, 2)


def _rows(padding, p):
    """Node -> {vertex: weight} of patch p."""
    return [{int(v): float(w) for v, w in zip(idx, wt) if w != 0} for idx, wt in zip(padding.index[p], padding.weight[p])]


def test_tables_have_the_sizes_of_table_5_1_and_affine_weights(plane):
    sr, padding = plane
    assert padding.index.shape[:2] == (sr.n_base_faces, 276) and padding.grid.n_padded == 267
    np.testing.assert_allclose(padding.weight.sum(axis=-1), 1.0)  # padding commutes with translations
    assert (padding.weight >= 0).all()
    # the patch nodes are the patch's own vertices
    np.testing.assert_array_equal(padding.index[:, padding.grid.patch_nodes, 0], sr.patch_vertices)


def test_padding_of_an_interior_patch_is_the_true_2_ring(plane):
    sr, padding = plane
    grid = padding.grid
    interior = np.flatnonzero(padding.corner_closed.all(axis=1) & (padding.corner_degree == 6).all(axis=1))
    assert len(interior) > 0
    edges = np.concatenate([sr.faces[:, [0, 1]], sr.faces[:, [1, 2]], sr.faces[:, [2, 0]]])
    n = sr.n_vertices
    adjacency = sp.coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n)).tocsr()
    adjacency = ((adjacency + adjacency.T) > 0).astype(float)
    for p in interior:
        padded = padding.index[p, grid.padded_nodes]
        assert (padding.weight[p, grid.padded_nodes, 0] == 1.0).all()  # every padded node is one mesh vertex
        vertices = padded[:, 0]
        distance = csgraph.shortest_path(adjacency, indices=sr.patch_vertices[p], unweighted=True).min(axis=0)
        assert set(vertices) == set(np.flatnonzero(distance <= 2))  # exactly the 2-ring of the patch
        assert len(set(vertices)) == 267
        # lattice neighbours are mesh neighbours, and the ring distance is the mesh distance
        node_vertex = padding.index[p, :, 0]
        for a, b in grid.edges:
            if grid.in_padded[a] and grid.in_padded[b]:
                assert adjacency[node_vertex[a], node_vertex[b]] == 1
        np.testing.assert_array_equal(distance[vertices], grid.patch_distance[grid.padded_nodes])
    # on a flat regular lattice the padding continues the patch's affine grid
    positions = padding.apply(sr.vertices)
    corners = sr.vertices[sr.base_faces]
    i, j = grid.coords.T / 16.0
    expected = (corners[:, None, 0] + i[None, :, None] * (corners[:, None, 1] - corners[:, None, 0])
                + j[None, :, None] * (corners[:, None, 2] - corners[:, None, 0]))
    np.testing.assert_allclose(positions[interior][:, grid.in_padded], expected[interior][:, grid.in_padded], atol=1e-12)


def test_a_patch_at_the_shape_boundary_pads_with_repeated_boundary_vertices(plane):
    sr, padding = plane
    n = 16
    patch, side = map(int, np.argwhere(padding.boundary)[0])
    # rotate the patch so that its boundary side becomes side c0-c1 (j = 0): rotation = re-gridding
    table = sr.patch_vertices[:, padding.grid.patch_rotation(side)] if side else sr.patch_vertices
    rotated = patch_padding(table, 4, 2)
    assert rotated.boundary[patch, 0]
    grid = rotated.grid
    rows = _rows(rotated, patch)

    def boundary_vertex(i):
        return int(table[patch, grid_index(i, 0, n)])

    for i in range(2, n):  # away from the corners
        # two rows out: the boundary vertex at the foot of the perpendicular, repeated
        assert rows[grid.node_of(i, -2)] == {boundary_vertex(i - 1): 1.0}
        # one row out (between two boundary vertices): their mean
        assert rows[grid.node_of(i, -1)] == {boundary_vertex(i - 1): 0.5, boundary_vertex(i): 0.5}
    boundary = {boundary_vertex(i) for i in range(n + 1)}
    across = [grid.node_of(i, j) for i in range(-2, n + 3) for j in (-1, -2) if grid.node_of(i, j) >= 0
              and grid.in_padded[grid.node_of(i, j)] and 0 <= i + j and i <= n]
    for node in across:
        assert set(rows[node]) <= boundary  # nothing from beyond the shape


@pytest.mark.parametrize("mesh", [planar_grid, icosahedron, double_cone])
def test_padding_of_a_rotated_patch_is_the_rotated_padding(mesh):
    vertices, faces = mesh()
    sr = subdivide(vertices, faces, 4)
    padding = patch_padding(sr.patch_vertices, 4, 2)
    grid = padding.grid
    values = np.random.default_rng(0).normal(size=(sr.n_vertices, 3))
    padded = padding.apply(values)
    for turns in (1, 2, 3):
        rotated = patch_padding(sr.patch_vertices[:, grid.patch_rotation(turns)], 4, 2)
        np.testing.assert_allclose(rotated.apply(values), padded[:, grid.rotation(turns)], atol=1e-12)


def test_low_degree_corners_interpolate_and_high_degree_corners_take_ring_vertices():
    # icosahedron: every corner has degree 5 -> interpolated nodes near the corners
    sr = subdivide(*icosahedron(), 4)
    padding = patch_padding(sr.patch_vertices, 4, 2)
    assert (padding.corner_degree == 5).all() and padding.corner_closed.all()
    ring = padding.grid.padded_nodes
    fractional = (padding.weight[:, ring] % 1 != 0).any(axis=-1)
    assert fractional.any() and fractional.sum(axis=1).max() <= 3 * 6  # only near the three corners
    # bipyramid: apices of degree 8 -> the closest vertices, no interpolation there
    sr = subdivide(*double_cone(8), 4)
    padding = patch_padding(sr.patch_vertices, 4, 2)
    assert set(np.unique(padding.corner_degree)) == {4, 8}
    apex_patch = int(np.flatnonzero((padding.corner_degree == 8).any(axis=1))[0])
    slot = int(np.flatnonzero(padding.corner_degree[apex_patch] == 8)[0])
    from meshae.patches.padding import _template

    template = _template(4, 2)
    near_apex = np.flatnonzero((template.corner == slot) & (template.radius <= 2) & (template.position > 2 * template.radius)
                               & (template.position < 5 * template.radius))
    assert len(near_apex) == 7
    weights = padding.weight[apex_patch, near_apex]
    assert ((weights == 1.0).sum(axis=-1) == 1).all()  # one mesh vertex each
    chosen = padding.index[apex_patch, near_apex, 0]
    assert len(set(chosen)) == 7  # distinct ring vertices


def test_torch_gather_matches_numpy_and_the_cache_returns_the_same_tables(plane):
    sr, padding = plane
    index, weight = padding_tensors(padding)
    frames = torch.randn(2, sr.n_vertices, 3, dtype=torch.float64)
    out = pad_patches(frames, index, weight.double())
    np.testing.assert_allclose(out.numpy(), padding.apply(frames.numpy()), atol=1e-12)
    assert patch_padding(sr.patch_vertices.copy(), 4, 2) is padding
    with pytest.raises(ValueError, match="does not fit refinement level"):
        patch_padding(sr.patch_vertices, 3, 2)
