"""Projection onto a surface (§7.2 iii) and the barycentric parametrization both ways (§6.2.4)."""

from __future__ import annotations

import igl
import numpy as np
import pytest
import trimesh

from meshae.errors import MeshDataError
from meshae.remesh.parametrize import BarycentricMap, parametrize, sr_to_ir, transfer_to_frames
from meshae.remesh.project import barycentric_coordinates, project_to_surface
from meshae.remesh.subdivide import subdivide

OCTAHEDRON_V = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
OCTAHEDRON_F = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])


def _rotation(seed: int) -> np.ndarray:
    q, r = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def test_projected_points_lie_on_the_surface_with_valid_barycentrics():
    sphere = trimesh.creation.icosphere(3)
    points = np.random.default_rng(0).normal(size=(500, 3))
    projection = project_to_surface(points, sphere.vertices, sphere.faces)
    again, _, _ = igl.point_mesh_squared_distance(projection.points, sphere.vertices, sphere.faces.astype(np.int64))
    assert np.sqrt(again).max() < 1e-12
    assert projection.barycentric.min() >= 0 and np.allclose(projection.barycentric.sum(1), 1.0)
    rebuilt = np.einsum("nk,nkd->nd", projection.barycentric, sphere.vertices[sphere.faces[projection.face_index]])
    assert np.allclose(rebuilt, projection.points, atol=1e-14)
    exact = np.abs(np.abs(np.linalg.norm(points, axis=1) - 1.0) - projection.distance)
    assert exact.max() < 0.01  # distance to an icosphere of radius 1 differs from | |p| - 1 | by the facet sag


def test_degenerate_triangles_get_finite_segment_coordinates():
    a = np.array([[0.0, 0, 0], [0, 0, 0], [1, 1, 1]])
    b = np.array([[2.0, 0, 0], [0, 0, 0], [1, 1, 1]])
    c = np.array([[1.0, 0, 0], [0, 0, 0], [1, 1, 1]])  # collinear, a point, a point
    points = np.array([[0.5, 0, 0], [0, 0, 0], [1, 1, 1]])
    coords = barycentric_coordinates(points, a, b, c)
    assert np.isfinite(coords).all() and np.allclose(coords.sum(1), 1.0)
    assert np.allclose((coords[:, :, None] * np.stack([a, b, c], 1)).sum(1), points)
    # a mesh with a zero-area face where the closest point lies
    vertices = np.array([[0.0, 0, 0], [1, 0, 0], [0.5, 0, 0], [0, 1, 0]])
    faces = np.array([[0, 1, 2], [0, 1, 3]])
    projection = project_to_surface(np.array([[0.25, -0.5, 0.0]]), vertices, faces)
    assert np.isfinite(projection.barycentric).all()
    assert np.allclose(projection.points, [[0.25, 0.0, 0.0]], atol=1e-12)


def test_projection_rejects_bad_input_with_the_source_named():
    sphere = trimesh.creation.icosphere(1)
    with pytest.raises(MeshDataError, match="NaN"):
        project_to_surface(np.array([[np.nan, 0, 0]]), sphere.vertices, sphere.faces, source="probe")
    bad = sphere.vertices.copy()
    bad[3] = np.inf
    with pytest.raises(MeshDataError, match="template.obj"):
        project_to_surface(np.zeros((1, 3)), bad, sphere.faces, source="template.obj")


def test_round_trip_on_the_same_surface_reproduces_the_vertices():
    sphere = trimesh.creation.icosphere(3)
    # SR = the same mesh: both maps are exact
    param = parametrize(sphere.vertices, sphere.faces, sphere.vertices, sphere.faces)
    back = sr_to_ir(param, transfer_to_frames(param, sphere.vertices))
    assert np.abs(back - sphere.vertices).max() < 1e-12
    # SR = a subdivided octahedron projected onto the sphere: the error is the facet sag only
    sr = subdivide(OCTAHEDRON_V, OCTAHEDRON_F, 4)
    on_sphere = project_to_surface(sr.vertices, sphere.vertices, sphere.faces).points
    param = parametrize(on_sphere, sr.faces, sphere.vertices, sphere.faces)
    assert param.sr_distance.max() < 1e-12
    back = sr_to_ir(param, transfer_to_frames(param, sphere.vertices))
    error = np.linalg.norm(back - sphere.vertices, axis=1)
    assert error.mean() < 1e-2 and error.max() < 2e-2
    assert np.allclose(error, param.ir_distance, atol=1e-12)  # IR vertex -> its closest SR point


def test_transfer_to_rigidly_moved_frames_moves_the_sr_mesh_the_same_way():
    sphere = trimesh.creation.icosphere(2)
    sr = subdivide(OCTAHEDRON_V, OCTAHEDRON_F, 3)
    param = parametrize(project_to_surface(sr.vertices, sphere.vertices, sphere.faces).points, sr.faces, sphere.vertices, sphere.faces)
    template_sr = transfer_to_frames(param, sphere.vertices)
    rotations = np.stack([_rotation(seed) for seed in range(4)])
    shifts = np.random.default_rng(1).normal(size=(4, 1, 3))
    frames = np.einsum("tij,nj->tni", rotations, sphere.vertices) + shifts
    moved = transfer_to_frames(param, frames)
    expected = np.einsum("tij,nj->tni", rotations, template_sr) + shifts
    assert moved.shape == (4, sr.n_vertices, 3)
    assert np.abs(moved - expected).max() < 1e-12
    # values with a trailing feature dimension other than 3 and a batch of frames both work
    scalar = transfer_to_frames(param, sphere.vertices[None, :, :1].repeat(2, 0))
    assert scalar.shape == (2, sr.n_vertices, 1)


def test_barycentric_map_matrix_equals_apply_and_checks_shapes():
    sphere = trimesh.creation.icosphere(2)
    projection = project_to_surface(np.random.default_rng(3).normal(size=(50, 3)), sphere.vertices, sphere.faces)
    mapping = BarycentricMap.from_projection(projection, sphere.faces, len(sphere.vertices))
    assert np.allclose(mapping.matrix() @ sphere.vertices, mapping.apply(sphere.vertices))
    assert np.allclose(mapping.matrix().sum(1), 1.0)
    with pytest.raises(ValueError, match="expected values of shape"):
        mapping.apply(np.zeros((10, 3)))
