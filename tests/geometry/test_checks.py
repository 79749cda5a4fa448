"""Mesh defect report and repair (checks.py) on built cases and the real GALLOP frames."""

from __future__ import annotations

import numpy as np
import pytest

from geometry_meshes import cube, load_npz_frame, two_cones_touching_at_a_vertex, unit_sphere
from meshae.errors import MeshDataError
from meshae.geometry.checks import (
    check_mesh,
    clean_mesh,
    degenerate_faces,
    duplicate_vertex_groups,
    face_areas,
)
from meshae.geometry.mesh import Mesh


def cube_soup() -> Mesh:
    """The cube with every face owning its own three vertices (36 V): 8 groups of duplicates."""
    box = cube()
    vertices = box.vertices[box.faces.reshape(-1)]
    return Mesh(vertices, np.arange(36).reshape(12, 3), name="soup")


def test_clean_cube_report():
    report = check_mesh(cube())
    assert report.n_degenerate_faces == 0
    assert report.n_duplicate_vertices == 0
    assert report.n_boundary_edges == 0
    assert report.n_components == 1
    assert report.euler_characteristic == 2
    assert report.is_manifold and report.is_closed


def test_face_areas_of_unit_right_triangles():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 2.0]])
    faces = np.array([[0, 1, 2], [0, 1, 3]])
    assert np.allclose(face_areas(vertices, faces), [0.5, 1.0])
    assert np.allclose(face_areas(np.stack([vertices, 2 * vertices]), faces), [[0.5, 1.0], [2.0, 4.0]])


def test_one_area_helper_for_numpy_and_torch():
    """``triangle_cross`` / ``triangle_areas`` (mesh.py) serve numpy and differentiable torch callers alike."""
    import torch

    from meshae.geometry.mesh import triangle_areas, triangle_cross, vertex_areas

    sphere = unit_sphere(2)
    corners = sphere.vertices[sphere.faces]
    expected_cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    np.testing.assert_array_equal(triangle_cross(corners), expected_cross)
    areas = face_areas(sphere.vertices, sphere.faces)
    np.testing.assert_array_equal(triangle_areas(corners), areas)
    torch_vertices = torch.tensor(sphere.vertices, requires_grad=True)
    torch_areas = triangle_areas(torch_vertices[torch.as_tensor(sphere.faces)])
    np.testing.assert_allclose(torch_areas.detach().numpy(), areas, rtol=1e-12)
    torch_areas.sum().backward()
    assert torch.isfinite(torch_vertices.grad).all() and torch_vertices.grad.abs().sum() > 0
    frames = np.stack([sphere.vertices, 3 * sphere.vertices])
    np.testing.assert_allclose(vertex_areas(frames, sphere.faces).sum(axis=-1), [areas.sum(), 9 * areas.sum()])


def test_soup_is_reported_and_merged_back_to_a_closed_cube():
    soup = cube_soup()
    report = check_mesh(soup)
    assert report.n_duplicate_vertices == 36
    assert len(report.duplicate_groups) == 8
    assert all(len(group) in (3, 4, 5, 6) for group in report.duplicate_groups)
    assert report.n_boundary_edges == 36
    assert report.n_components == 12
    cleaned, maps = clean_mesh(soup)
    assert (cleaned.n_vertices, cleaned.n_faces) == (8, 12)
    after = check_mesh(cleaned)
    assert after.is_closed and after.is_manifold and after.euler_characteristic == 2
    assert np.array_equal(cleaned.vertices, soup.vertices[maps.new_to_old_vertex])
    assert np.array_equal(maps.vertex_map[maps.new_to_old_vertex], np.arange(8))
    # every old vertex maps to a new vertex at the same position
    assert np.allclose(cleaned.vertices[maps.vertex_map], soup.vertices)


def test_degenerate_faces_relative_tolerance_and_repeated_indices():
    sphere = unit_sphere(1)
    vertices = np.concatenate([sphere.vertices, sphere.vertices[:1] + 1e-13])  # coincident copy of 0
    extra = np.array([[0, 1, 1], [0, sphere.n_vertices, 1]])  # repeated index; zero area
    faces = np.concatenate([sphere.faces, extra])
    bad = degenerate_faces(vertices, faces)
    assert bad.tolist() == [len(faces) - 2, len(faces) - 1]
    # the same mesh a million times larger reports the same faces: the tolerance is relative
    assert degenerate_faces(vertices * 1e6, faces).tolist() == bad.tolist()
    groups = duplicate_vertex_groups(vertices)
    assert [g.tolist() for g in groups] == [[0, sphere.n_vertices]]
    cleaned, maps = clean_mesh(Mesh(vertices, faces))
    assert cleaned.n_faces == sphere.n_faces and cleaned.n_vertices == sphere.n_vertices
    assert np.array_equal(maps.kept_faces, np.arange(sphere.n_faces))
    assert maps.vertex_map[sphere.n_vertices] == maps.vertex_map[0]


def test_unreferenced_vertices_are_reported_and_dropped():
    box = cube()
    vertices = np.concatenate([box.vertices, [[5.0, 5.0, 5.0]]])
    mesh = Mesh(vertices, box.faces)
    report = check_mesh(mesh)
    assert report.unreferenced_vertices.tolist() == [8]
    cleaned, maps = clean_mesh(mesh)
    assert cleaned.n_vertices == 8 and maps.vertex_map[8] == -1


def test_nonmanifold_vertex_is_reported():
    report = check_mesh(two_cones_touching_at_a_vertex())
    assert report.n_nonmanifold_vertices == 1 and report.nonmanifold_vertices.tolist() == [0]
    assert not report.is_manifold and report.is_closed


def test_clean_mesh_keeps_frames_consistent():
    soup = cube_soup()
    frames = np.stack([soup.vertices, 2.0 * soup.vertices])
    cleaned, maps = clean_mesh(Mesh(soup.vertices, soup.faces, frames=frames))
    assert cleaned.frames.shape == (2, 8, 3)
    assert np.allclose(cleaned.frames[1], 2.0 * cleaned.vertices)


def test_clean_mesh_of_only_degenerate_faces_raises():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0.0]])
    with pytest.raises(MeshDataError):
        clean_mesh(Mesh(vertices, np.array([[0, 1, 2]])))


# zero-area faces of frame 0 (coincident vertices in the source files; SOURCES.md §1c) and
# what check_mesh measures beside them
GALLOP_SEMIREGULAR = {
    "horse": dict(degenerate=26, duplicates=34, groups=16, boundary=48),
    "camel": dict(degenerate=50, duplicates=54, groups=25, boundary=0),
    "elephant": dict(degenerate=16, duplicates=17, groups=8, boundary=0),
}


@pytest.mark.shared_data
@pytest.mark.parametrize("animal", sorted(GALLOP_SEMIREGULAR))
def test_gallop_semiregular_frame0_defects(shared_data, animal):
    expected = GALLOP_SEMIREGULAR[animal]
    mesh = load_npz_frame(shared_data / f"gallop/semiregular/{animal}_gallop_r4.npz")
    report = check_mesh(mesh)
    assert report.n_degenerate_faces == expected["degenerate"]
    assert report.n_duplicate_vertices == expected["duplicates"]
    assert len(report.duplicate_groups) == expected["groups"]
    assert report.n_boundary_edges == expected["boundary"]
    assert report.n_nonmanifold_edges == 0 and report.n_components == 1
    cleaned, maps = clean_mesh(mesh)
    after = check_mesh(cleaned)
    assert after.n_degenerate_faces == 0 and after.n_duplicate_vertices == 0
    assert after.n_nonmanifold_edges == 0  # the folded fins left by merging cancel
    assert after.n_boundary_edges == expected["boundary"]
    assert cleaned.n_vertices == mesh.n_vertices - (expected["duplicates"] - expected["groups"])
    assert np.array_equal(cleaned.vertices, mesh.vertices[maps.new_to_old_vertex])
    if animal == "elephant":
        assert after.is_closed and after.is_manifold and after.euler_characteristic == 2
