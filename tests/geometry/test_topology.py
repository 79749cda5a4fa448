"""Connectivity of §2.1 on meshes with known counts, and on the real GALLOP meshes."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from geometry_meshes import (
    cube,
    load_npz_frame,
    load_obj,
    open_cylinder,
    two_cones_touching_at_a_vertex,
    two_disjoint_spheres,
    two_tetrahedra_sharing_an_edge,
    unit_sphere,
)
from meshae.geometry import topology as T


def test_cube_edges_are_unique_sorted_and_closed():
    mesh = cube()
    edges = T.edges(mesh.faces)
    assert edges.shape == (18, 2)
    assert np.all(edges[:, 0] < edges[:, 1])
    assert len(np.unique(edges, axis=0)) == 18
    incidence = T.edge_incidence(mesh.faces)
    assert np.all(incidence.face_counts == 2)
    # face_edges points at the right edges
    f = mesh.faces
    assert np.array_equal(incidence.edges[incidence.face_edges[:, 0]], np.sort(f[:, [0, 1]], axis=1))
    assert T.boundary_edges(mesh.faces).shape == (0, 2)
    assert T.euler_characteristic(mesh.faces) == 2
    assert T.boundary_loops(mesh.faces) == []


def test_open_cylinder_has_two_boundary_loops():
    sections, rings = 16, 5
    mesh = open_cylinder(sections, rings)
    assert T.boundary_edges(mesh.faces).shape[0] == 2 * sections
    assert T.nonmanifold_edges(mesh.faces).shape[0] == 0
    assert T.nonmanifold_vertices(mesh.faces).size == 0
    assert T.euler_characteristic(mesh.faces) == 0  # annulus
    loops = T.boundary_loops(mesh.faces)
    assert sorted(len(loop) for loop in loops) == [sections, sections]
    bottom = next(loop for loop in loops if loop.max() < sections)
    top = next(loop for loop in loops if loop.min() >= (rings - 1) * sections)
    assert set(bottom.tolist()) == set(range(sections))
    assert set(top.tolist()) == set(range((rings - 1) * sections, rings * sections))
    # consecutive loop vertices are boundary edges
    boundary = {tuple(e) for e in T.boundary_edges(mesh.faces).tolist()}
    for loop in loops:
        steps = np.sort(np.stack([loop, np.roll(loop, -1)], axis=1), axis=1)
        assert all(tuple(s) in boundary for s in steps.tolist())


def test_two_tetrahedra_sharing_an_edge_is_one_nonmanifold_edge():
    mesh = two_tetrahedra_sharing_an_edge()
    assert T.nonmanifold_edges(mesh.faces).tolist() == [[0, 1]]
    assert T.edge_incidence(mesh.faces).face_counts.max() == 4
    assert T.boundary_edges(mesh.faces).shape[0] == 0
    assert T.nonmanifold_vertices(mesh.faces).size == 0  # the fans are joined across the edge
    assert T.euler_characteristic(mesh.faces) == 6 - 11 + 8


def test_two_cones_touching_at_a_vertex_is_one_nonmanifold_vertex():
    mesh = two_cones_touching_at_a_vertex()
    assert T.nonmanifold_vertices(mesh.faces).tolist() == [0]
    assert T.nonmanifold_edges(mesh.faces).shape[0] == 0
    assert T.boundary_edges(mesh.faces).shape[0] == 0
    n_components, _, _ = T.connected_components(mesh.faces)
    assert n_components == 1  # touching at a vertex still connects
    assert T.euler_characteristic(mesh.faces) == 7 - 12 + 8


def test_bowtie_boundary_splits_at_the_pinch_vertex():
    vertices = np.array([[0, 0, 0], [1, 1, 0], [1, -1, 0], [-1, 1, 0], [-1, -1, 0.0]])
    faces = np.array([[0, 1, 2], [0, 4, 3]])
    assert T.nonmanifold_vertices(faces).tolist() == [0]
    loops = T.boundary_loops(faces)
    assert sorted(sorted(loop.tolist()) for loop in loops) == [[0, 1, 2], [0, 3, 4]]
    n_edges_in_loops = sum(len(loop) for loop in loops)  # closed loops: as many edges as vertices
    assert n_edges_in_loops == T.boundary_edges(faces).shape[0] == 6


def test_adjacency_valences_and_rings_on_icosphere():
    mesh = unit_sphere(2)  # 162 vertices: 12 of valence 5, 150 of valence 6
    adjacency = T.adjacency_matrix(mesh.faces, mesh.n_vertices)
    assert sp.isspmatrix_csr(adjacency)
    assert (adjacency != adjacency.T).nnz == 0
    valence = T.valences(adjacency)
    assert np.bincount(valence).tolist()[5:] == [12, 150]
    assert adjacency.nnz == 2 * T.edges(mesh.faces).shape[0]
    ring1 = T.ring_matrix(adjacency, 1)
    assert (ring1 != (adjacency > 0)).nnz == 0
    ring2 = T.ring_matrix(adjacency, 2)
    assert ring2.diagonal().sum() == 0
    for vertex in (0, 17, 161):
        assert np.array_equal(T.vertex_neighbors(adjacency, vertex), np.flatnonzero(adjacency[vertex].toarray()))
        assert np.array_equal(T.ring_neighbors(adjacency, vertex, 2), ring2[vertex].indices)
    # a regular (valence-6) vertex far from the irregular ones has 6 + 12 two-ring vertices
    regular = np.flatnonzero(valence == 6)
    sizes = np.diff(ring2.indptr)[regular]
    assert sizes.max() == 18


def test_octahedron_rings():
    vertices = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1.0]])
    faces = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])
    adjacency = T.adjacency_matrix(faces)
    assert T.vertex_neighbors(adjacency, 4).tolist() == [0, 1, 2, 3]
    assert T.ring_neighbors(adjacency, 4, 1).tolist() == [0, 1, 2, 3]
    assert T.ring_neighbors(adjacency, 4, 2).tolist() == [0, 1, 2, 3, 5]
    with pytest.raises(ValueError):
        T.ring_matrix(adjacency, 0)


def test_components_label_vertices_and_faces():
    mesh = two_disjoint_spheres(1)
    n = mesh.n_vertices
    faces = mesh.faces
    n_components, vertex_labels, face_labels = T.connected_components(faces, n + 1)  # + 1 unreferenced
    assert n_components == 2
    assert vertex_labels[-1] == -1
    assert np.all(vertex_labels[: n // 2] == 0) and np.all(vertex_labels[n // 2 : n] == 1)
    assert np.array_equal(face_labels, np.repeat([0, 1], len(faces) // 2))
    assert T.euler_characteristic(faces) == 4
    assert T.referenced_vertices(faces, n + 1).sum() == n


@pytest.mark.shared_data
def test_gallop_horse_irregular_topology(shared_data):
    mesh = load_npz_frame(shared_data / "gallop/irregular/horse_gallop.npz")
    assert T.boundary_edges(mesh.faces).shape[0] == 19
    assert T.nonmanifold_edges(mesh.faces).shape[0] == 0
    loops = T.boundary_loops(mesh.faces)
    assert sorted(len(loop) for loop in loops) == [3, 16]  # 19 boundary edges in two holes
    assert T.euler_characteristic(mesh.faces) == 0  # genus 0 with two holes


@pytest.mark.shared_data
def test_gallop_camel_reference_is_nonmanifold(shared_data):
    mesh = load_obj(shared_data / "gallop/reference/camel/camel-gallop-reference.obj")
    assert (mesh.n_vertices, mesh.n_faces) == (21887, 43814)
    assert T.nonmanifold_edges(mesh.faces).shape[0] == 26
    assert T.boundary_edges(mesh.faces).shape[0] == 5
    # a closed 3-loop, and a 2-edge open chain whose closing edge is one of the non-manifold edges
    loops = sorted((loop.tolist() for loop in T.boundary_loops(mesh.faces)), key=len)
    assert sorted(len(loop) for loop in loops) == [3, 3]
    chain = next(loop for loop in loops if 19496 in loop)
    assert chain == [19497, 19496, 19619]
    assert [19497, 19619] in T.nonmanifold_edges(mesh.faces).tolist()
    assert T.nonmanifold_vertices(mesh.faces).size == 3


@pytest.mark.shared_data
def test_gallop_elephant_is_closed_sphere(shared_data):
    mesh = load_npz_frame(shared_data / "gallop/irregular/elephant_gallop.npz")
    assert T.boundary_edges(mesh.faces).shape[0] == 0
    assert T.nonmanifold_edges(mesh.faces).shape[0] == 0
    assert T.euler_characteristic(mesh.faces) == 2


@pytest.mark.shared_data
def test_nonmanifold_vertices_agree_with_libigl(shared_data):
    import igl

    from meshae.geometry.checks import clean_mesh

    # merging the coincident vertices of the horse frame pinches two vertices (edge-manifold
    # result, where libigl's vertex test is defined)
    cleaned, _ = clean_mesh(load_npz_frame(shared_data / "gallop/semiregular/horse_gallop_r4.npz"))
    assert T.nonmanifold_edges(cleaned.faces).shape[0] == 0
    igl_flags = np.asarray(igl.is_vertex_manifold(cleaned.faces)).astype(bool).ravel()
    expected = np.flatnonzero(~igl_flags)
    assert expected.size == 2
    assert np.array_equal(T.nonmanifold_vertices(cleaned.faces, cleaned.n_vertices), expected)
