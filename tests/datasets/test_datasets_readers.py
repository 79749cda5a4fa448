"""read_mesh / read_sequence: formats, vertex order, polygon fans, and every bad input."""

from __future__ import annotations

import numpy as np
import pytest

from dataset_files import grid_mesh, write_obj, write_off, write_ply_ascii, write_ply_binary, write_stl
from meshae.datasets.readers import fan_triangulate, read_mesh, read_sequence
from meshae.errors import MeshDataError

# Two polygons: a quad and a pentagon, sharing the edge 1-2.
POLY_VERTICES = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [2, 1, 0], [3, 0.5, 0]], float)
POLYGONS = [[0, 1, 2, 3], [1, 4, 6, 5, 2]]
POLY_TRIANGLES = [[0, 1, 2], [2, 3, 0], [1, 4, 6], [1, 6, 5], [1, 5, 2]]


def test_fan_triangulate_keeps_orientation_and_count():
    hexagon = np.array([[10, 11, 12, 13, 14, 15]])
    tris = fan_triangulate(hexagon)
    assert tris.tolist() == [[10, 11, 12], [10, 12, 13], [10, 13, 14], [10, 14, 15]]
    angles = np.linspace(0, 2 * np.pi, 7)[:-1]
    xy = np.stack([np.cos(angles), np.sin(angles)], 1)
    local = tris - 10
    e1, e2 = xy[local[:, 1]] - xy[local[:, 0]], xy[local[:, 2]] - xy[local[:, 0]]
    assert np.all(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] > 0)  # all counter-clockwise, as the hexagon


@pytest.mark.parametrize("writer", [write_obj, write_off, write_ply_ascii])
def test_polygons_split_into_the_same_triangles_in_every_text_format(tmp_path, writer):
    suffix = {write_obj: ".obj", write_off: ".off", write_ply_ascii: ".ply"}[writer]
    mesh = read_mesh(writer(tmp_path / f"poly{suffix}", POLY_VERTICES, POLYGONS))
    assert mesh.faces.tolist() == POLY_TRIANGLES
    np.testing.assert_array_equal(mesh.vertices, POLY_VERTICES)


def test_binary_ply_and_stl_round_trip(tmp_path):
    vertices, faces = grid_mesh(5, 4, seed=3)
    ply = read_mesh(write_ply_binary(tmp_path / "g.ply", vertices, faces))
    np.testing.assert_array_equal(ply.vertices, vertices.astype(np.float32))  # trimesh writes float32
    np.testing.assert_array_equal(ply.faces, faces)
    stl = read_mesh(write_stl(tmp_path / "g.stl", vertices, faces))
    assert stl.n_vertices == len(vertices)  # corners merged back (STL has no shared vertices)
    np.testing.assert_allclose(stl.vertices, vertices, atol=1e-6)  # STL stores float32
    np.testing.assert_array_equal(stl.faces, faces)


def test_obj_keeps_file_order_with_groups_texture_indices_and_negative_indices(tmp_path):
    path = tmp_path / "groups.obj"
    path.write_text(
        "o a\nv 9 9 9\nv 0 0 0\nv 1 0 0\nvt 0 0\nvt 1 0\nvn 0 0 1\nf 2/1/1 3/2/1 4//1\n"
        "o b\nusemtl red\nv 0 1 0\nv 1 1 0\nf -3 -1 -2\n"
    )
    mesh = read_mesh(path)
    assert mesh.n_vertices == 5  # the unused first vertex is kept: the file's order and count
    np.testing.assert_array_equal(mesh.vertices[0], [9, 9, 9])
    assert mesh.faces.tolist() == [[1, 2, 3], [2, 4, 3]]


@pytest.mark.shared_data
def test_horse_obj_keeps_8431_vertices_in_file_order(shared_data):
    path = shared_data / "gallop/irregular/horse-gallop/0001.obj"
    mesh = read_mesh(path)
    assert (mesh.n_vertices, mesh.n_faces) == (8431, 16843)
    first = np.array([float(t) for t in path.read_text().splitlines()[0].split()[1:]])
    np.testing.assert_array_equal(mesh.vertices[0], first)
    with np.load(shared_data / "gallop/irregular/horse_gallop.npz") as data:
        np.testing.assert_array_equal(mesh.faces, data["faces"])
        assert np.abs(mesh.vertices - data["vertices"][0]).max() < 1e-7  # float32 round trip


def _fault(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(MeshDataError) as info:
        read_mesh(path)
    assert name in str(info.value)
    return str(info.value)


def test_missing_file(tmp_path):
    with pytest.raises(MeshDataError, match=r"nothere\.obj: file not found"):
        read_mesh(tmp_path / "nothere.obj")


@pytest.mark.parametrize("name", ["empty.obj", "empty.ply", "empty.off", "empty.stl"])
def test_empty_file(tmp_path, name):
    assert "file is empty" in _fault(tmp_path, name, "  \n")


def test_unknown_extension_and_bad_content(tmp_path):
    assert "unknown mesh format '.xyz'" in _fault(tmp_path, "cloud.xyz", "0 0 0\n")
    assert "cannot parse as PLY" in _fault(tmp_path, "junk.ply", "this is not a ply file\n")
    assert "must start with 'OFF'" in _fault(tmp_path, "junk.off", "NOPE\n3 1 0\n")
    assert "announces 3 vertices and 1 faces" in _fault(tmp_path, "short.off", "OFF\n3 1 0\n0 0 0\n")


@pytest.mark.parametrize("writer,suffix", [(write_obj, ".obj"), (write_off, ".off"), (write_ply_ascii, ".ply")])
def test_nan_out_of_range_and_no_faces(tmp_path, writer, suffix):
    tri = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    bad = tri.copy()
    bad[1, 0] = np.nan
    for name, vertices, faces, fault in [
        ("nan", bad, [[0, 1, 2]], "NaN or infinite coordinates"),
        ("range", tri, [[0, 1, 3]], "face indices out of range"),
        ("nofaces", tri, [], "no faces"),
    ]:
        path = writer(tmp_path / f"{name}{suffix}", vertices, faces)
        with pytest.raises(MeshDataError) as info:
            read_mesh(path)
        assert path.name in str(info.value) and fault in str(info.value)


def test_read_sequence_stacks_frames_and_names_a_frame_with_other_connectivity(tmp_path):
    vertices, faces = grid_mesh(3, 2)
    paths = [write_obj(tmp_path / f"f{t}.obj", vertices + t, faces) for t in range(3)]
    got_faces, frames = read_sequence(paths)
    assert frames.shape == (3, len(vertices), 3)
    np.testing.assert_array_equal(frames[2], vertices + 2)
    np.testing.assert_array_equal(got_faces, faces)

    other = faces.copy()
    other[0] = other[0, [0, 2, 1]]
    write_obj(tmp_path / "f1.obj", vertices, other)
    with pytest.raises(MeshDataError, match=r"f1\.obj: frame connectivity differs from the first frame f0\.obj"):
        read_sequence(paths)
    write_obj(tmp_path / "f2.obj", np.vstack([vertices, [[9, 9, 9]]]), faces)
    write_obj(tmp_path / "f1.obj", vertices, faces)
    with pytest.raises(MeshDataError, match=r"f2\.obj: frame has 13 vertices but the first frame f0\.obj has 12"):
        read_sequence(paths)


def test_off_variants_comments_counts_on_header_line_and_face_colours(tmp_path):
    path = tmp_path / "variant.off"
    path.write_text(
        "OFF 4 2 0\n# a comment line\n0 0 0\n1 0 0  # trailing comment\n1 1 0\n0 1 0\n"
        "3 0 1 2 255 0 0\n3 0 2 3 0 255 0\n"
    )
    mesh = read_mesh(path)
    assert mesh.faces.tolist() == [[0, 1, 2], [0, 2, 3]]
    np.testing.assert_array_equal(mesh.vertices[2], [1, 1, 0])
