"""read_mesh / read_sequence: formats, vertex order, polygon fans, and every bad input."""

from __future__ import annotations

import numpy as np
import pytest

from dataset_files import (
    grid_mesh,
    join_segments,
    obj_segments,
    off_segments,
    ply_segments,
    stl_segments,
    write_obj,
    write_off,
    write_ply_ascii,
    write_ply_binary,
    write_segments,
    write_stl,
)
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
    assert "line 1: not a PLY file" in _fault(tmp_path, "junk.ply", "this is not a ply file\n")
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


# ------------------------------------------------------------------------------------------
# The reader defects of issue 11, one test each: counts, corner counts, relative indices,
# float32 range, bare exceptions, per-face list properties, continuations, lenient OFF
# headers, multi-solid STL.
# ------------------------------------------------------------------------------------------

QUAD_V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [2, 1, 0]], float)
QUADS = [[0, 1, 2, 3], [1, 4, 5, 2]]
QUAD_TRIANGLES = [[0, 1, 2], [2, 3, 0], [1, 4, 5], [5, 2, 1]]


def _lines(segments):
    return join_segments(segments).decode().splitlines(keepends=True)


def _write_lines(tmp_path, name, lines):
    path = tmp_path / name
    path.write_text("".join(lines))
    return path


def _error(path):
    with pytest.raises(MeshDataError) as info:
        read_mesh(path)
    message = str(info.value)
    assert str(path) in message
    return message


def test_ply_ascii_counts_are_checked_against_the_header(tmp_path):
    lines = _lines(ply_segments(QUAD_V, QUADS))
    header = next(i for i, line in enumerate(lines) if line.startswith("end_header")) + 1
    no_vertex = lines[: header + 2] + lines[header + 3 :]  # one vertex line missing
    message = _error(_write_lines(tmp_path, "no_vertex.ply", no_vertex))
    assert "announces 6 vertex + 2 face = 8 data lines, but the file ends after 7" in message
    message = _error(_write_lines(tmp_path, "no_last_face.ply", lines[:-1]))
    assert "announces 6 vertex + 2 face = 8 data lines, but the file ends after 7" in message
    message = _error(_write_lines(tmp_path, "extra_face.ply", lines + ["3 0 1 2\n"]))
    assert f"line {len(lines) + 1} is the first of 1 more" in message


def test_off_counts_are_checked_against_the_header(tmp_path):
    lines = _lines(off_segments(QUAD_V, QUADS))
    assert "announces 6 vertices and 2 faces" in _error(_write_lines(tmp_path, "short.off", lines[:3] + lines[4:]))
    message = _error(_write_lines(tmp_path, "long.off", lines + ["3 0 1 2\n"]))
    assert f"line {len(lines) + 1}: 1 data lines after the 6 vertices and 2 faces" in message


@pytest.mark.parametrize("suffix", [".ply", ".off"])
def test_a_face_whose_corner_count_disagrees_with_its_indices_is_an_error(tmp_path, suffix):
    make = ply_segments if suffix == ".ply" else off_segments
    lines = _lines(make(QUAD_V, QUADS))
    last = len(lines)  # the line number of the last face line
    for name, face, fault in [
        ("fewer", "4 1 4 5\n", "4 corners"),
        ("more", "3 1 4 5 2\n", "3 corners" if suffix == ".off" else "1 values after the last property"),
        ("two", "2 1 4\n", "2 corners"),
    ]:
        message = _error(_write_lines(tmp_path, f"{name}{suffix}", lines[:-1] + [face]))
        assert f"line {last}: " in message and fault in message, message
    mesh = read_mesh(_write_lines(tmp_path, f"quads{suffix}", lines))
    assert mesh.faces.tolist() == QUAD_TRIANGLES


def test_obj_relative_indices_resolve_against_the_vertices_read_so_far(tmp_path):
    path = tmp_path / "interleaved.obj"
    path.write_text(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n"  # the first three vertices
        "v 5 5 5\nv 6 5 5\nf -1 -2 -3\n"  # (v4, v3, v2): counted back from the fifth vertex
        "f 1 -1 -5\n"  # mixed absolute and relative
    )
    mesh = read_mesh(path)
    assert mesh.faces.tolist() == [[0, 1, 2], [4, 3, 2], [0, 4, 0]]
    vertices, polygons = QUAD_V, QUADS
    segments = obj_segments(vertices, polygons, interleave=True, relative=True)
    mesh = read_mesh(write_segments(tmp_path / "generated.obj", segments))
    assert mesh.faces.tolist() == QUAD_TRIANGLES
    np.testing.assert_array_equal(mesh.vertices, vertices)
    path.write_text("v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n")
    assert "line 3: face indices out of range: relative index -3 reaches before the first vertex" in _error(path)


@pytest.mark.parametrize("fmt", ["obj", "off", "ply", "ply-binary", "stl"])
def test_a_coordinate_beyond_float32_range_is_an_error_naming_the_line(tmp_path, fmt):
    vertices = QUAD_V.copy()
    vertices[2, 1] = 1e39  # finite in float64, inf in float32
    if fmt == "stl":
        path = write_segments(tmp_path / "big.stl", stl_segments([(vertices, [[0, 1, 2]])]))
        assert "line 6: facet 0 has NaN, infinite or beyond-float32 coordinates" in _error(path)  # its 3rd corner
        return
    make = {"obj": obj_segments, "off": off_segments, "ply": ply_segments, "ply-binary": ply_segments}[fmt]
    segments = make(vertices, QUADS, binary="<") if fmt == "ply-binary" else make(vertices, QUADS)
    path = write_segments(tmp_path / f"big.{fmt.split('-')[0]}", segments)
    message = _error(path)
    assert "vertex 2 has a coordinate beyond the float32 range" in message
    if fmt != "ply-binary":
        line = 1 + _lines(segments).index(next(s for s in _lines(segments) if "1e+39" in s))
        assert f"line {line}: vertex 2" in message


def test_faults_that_escaped_as_bare_exceptions_are_named_errors(tmp_path):
    lines = _lines(ply_segments(QUAD_V, QUADS))
    cut = _write_lines(tmp_path, "cut.ply", lines[:-1] + ["4 1 4"])  # cut inside the last face line
    assert f"line {len(lines)}: list 'vertex_indices' announces 4 corners, but the line has only 2" in _error(cut)
    huge = "99999999999999999999"
    path = tmp_path / "huge.obj"
    path.write_text(f"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 {huge}\n")
    assert f"line 4: face index '{huge}' is out of range (more than 64 bits)" in _error(path)
    off = _write_lines(tmp_path, "huge.off", _lines(off_segments(QUAD_V, QUADS))[:-1] + [f"4 1 4 5 {huge}\n"])
    assert f"face index '{huge}' is out of range" in _error(off)
    ply = _write_lines(tmp_path, "huge.ply", lines[:-1] + [f"4 1 4 5 {huge}\n"])
    assert f"'vertex_indices' value '{huge}' is out of range" in _error(ply)
    ply = _write_lines(tmp_path, "wide.ply", lines[:-1] + ["4 1 4 5 4294967296\n"])  # beyond int32
    assert "'vertex_indices' value 4294967296 does not fit its declared type int32" in _error(ply)
    path.write_text("v 0 0 1_0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")  # Python's float() would take 1_0
    assert "line 1: vertex coordinate '1_0' is not a number" in _error(path)


@pytest.mark.parametrize("binary", [None, "<", ">"])
def test_ply_per_face_texture_coordinates_do_not_shift_the_faces(tmp_path, binary):
    segments = ply_segments(POLY_VERTICES, POLYGONS, binary=binary, face_texcoords=True, vertex_normals=True)
    mesh = read_mesh(write_segments(tmp_path / "meshlab.ply", segments))
    np.testing.assert_array_equal(mesh.vertices, POLY_VERTICES)  # no vertex split by texture coordinates
    assert mesh.faces.tolist() == POLY_TRIANGLES


@pytest.mark.parametrize("texcoords", [False, True])
def test_binary_ply_mixed_arity_runs_and_exact_length(tmp_path, texcoords):
    vertices, faces = grid_mesh(8, 8, seed=1)
    quads = [[0, 1, 2, 3], [4, 5, 6, 7]]
    # long runs of equal layout (one numpy view each), then arities that change every face
    polygons = [list(f) for f in faces[:40]] + quads * 20 + [list(f) for f in faces[40:]]
    polygons += [p for f in faces[:30] for p in (list(f), quads[0], [4, 5, 6, 7, 8])]
    expected = [t for poly in polygons for t in fan_triangulate(np.array([poly])).tolist()]
    data = join_segments(ply_segments(vertices, polygons, binary="<", face_texcoords=texcoords))
    mesh = read_mesh(write_segments(tmp_path / "mixed.ply", [("", 0, data)]))
    assert mesh.faces.tolist() == expected
    np.testing.assert_array_equal(mesh.vertices, vertices)
    (tmp_path / "trailing.ply").write_bytes(data + b"\0\0")
    assert "2 bytes after the last element the header announces" in _error(tmp_path / "trailing.ply")
    (tmp_path / "cut.ply").write_bytes(data[:-3])
    assert "file ends inside face" in _error(tmp_path / "cut.ply")


def test_obj_line_continuations_and_unknown_statements(tmp_path):
    path = write_segments(tmp_path / "cont.obj", obj_segments(QUAD_V, QUADS, continuation=True, extras=True))
    assert "\\\n" in path.read_text()
    mesh = read_mesh(path)
    assert mesh.faces.tolist() == QUAD_TRIANGLES
    path.write_text("v 0 0 0\nv 1 0 \\\n 0\nv 0 1 0\nf 1 2 3\nf 1 \\\n 3 7\n")
    assert "line 6: face indices out of range: index 7, but the file defines 3 vertices" in _error(path)
    path.write_text("v 0 0 0\nv 1 0 0\nx 0 1 0\nf 1 2 3\n")
    assert "line 3: unknown OBJ statement 'x'" in _error(path)


def test_off_with_whitespace_and_comments_before_its_header(tmp_path):
    segments = off_segments(QUAD_V, QUADS, comments=True)
    assert join_segments(segments).startswith(b"\n  #")
    mesh = read_mesh(write_segments(tmp_path / "lead.off", segments))
    assert mesh.faces.tolist() == QUAD_TRIANGLES
    np.testing.assert_array_equal(mesh.vertices, QUAD_V)
    (tmp_path / "bom.off").write_bytes(b"\xef\xbb\xbf  OFF\r\n3 1 0\r\n0 0 0\r\n1 0 0\r\n0 1 0\r\n3 0 1 2\r\n")
    assert read_mesh(tmp_path / "bom.off").faces.tolist() == [[0, 1, 2]]


@pytest.mark.parametrize("binary", [False, True])
def test_multi_solid_stl_reads_as_one_multi_part_mesh(tmp_path, binary):
    a_v, a_f = grid_mesh(2, 1)
    b_v = a_v.copy()
    b_v[:, 2] = 1.0
    parts = [(a_v, a_f), (b_v + [1, 0, 0], a_f)]  # the second part touches the first one's x = 2 edge
    mesh = read_mesh(write_segments(tmp_path / "two.stl", stl_segments(parts, binary=binary)))
    assert mesh.n_vertices == 2 * len(a_v)  # merged within each solid, not across solids
    np.testing.assert_array_equal(mesh.vertices, np.vstack([a_v, b_v + [1, 0, 0]]))
    np.testing.assert_array_equal(mesh.faces, np.vstack([a_f, a_f + len(a_v)]))


def test_stl_corner_merging_survives_a_hash_collision(tmp_path, monkeypatch):
    import meshae.datasets.readers as readers

    vertices, faces = grid_mesh(4, 3, seed=5)
    path = write_segments(tmp_path / "g.stl", stl_segments([(vertices, faces)], binary=True))
    monkeypatch.setattr(readers, "_HASH", np.zeros(3, dtype=np.uint64))  # every corner collides
    mesh = read_mesh(path)
    np.testing.assert_array_equal(mesh.vertices, vertices.astype(np.float32))
    np.testing.assert_array_equal(mesh.faces, faces)


def test_off_face_colours_must_be_consistent(tmp_path):
    # "3 0 1 2 255 0 0" with the index 12 split into "1 2" would read as a face with an RGBA colour
    path = tmp_path / "colours.off"
    path.write_text("OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2 255 0 0\n3 0 2 3 3 0 255 0\n")
    assert "line 8: face has 4 colour components, but the first face (line 7) has 3" in _error(path)


def test_stl_structure_faults(tmp_path):
    vertices, faces = grid_mesh(2, 1)
    text = join_segments(stl_segments([(vertices, faces)])).decode()
    path = tmp_path / "bad.stl"
    path.write_text(text.replace("endsolid part0\n", ""))
    assert "file ends inside the solid opened at line 1 (no 'endsolid'" in _error(path)
    path.write_text(text.replace("outer loop", "outer lop", 1))
    assert "line 3: expected 'loop' in facet 0, found 'lop'" in _error(path)
    data = join_segments(stl_segments([(vertices, faces)], binary=True))
    path.write_bytes(data[:-1])
    assert f"as binary STL its header announces {len(faces)} facets" in _error(path)
    path.write_bytes(b"x" * 80 + b"\0\0\0\0")  # a binary STL of no facets
    assert "file holds no vertices and no faces" in _error(path)


def test_ply_header_faults(tmp_path):
    header = _lines(ply_segments(QUAD_V, QUADS))[:10]
    body = _lines(ply_segments(QUAD_V, QUADS))[10:]
    assert header[-1] == "end_header\n"
    for name, lines, fault in [
        ("noformat", header[:1] + header[2:], "PLY header has no 'format' line"),
        ("version", header[:1] + ["format ascii 2.0\n"] + header[2:], "line 2: expected one 'format"),
        ("noend", header[:-1] + body, "line 10: unknown PLY header line '0.0'"),  # data read as header
        ("noprops", header[:-1] + ["element junk 5\n", "end_header\n"], "line 10: element 'junk' declares no"),
        ("type", header[:4] + ["property real x\n"] + header[5:], "line 5: expected 'property TYPE NAME'"),
        ("nox", header[:4] + ["property double w\n"] + header[5:], "'vertex' element lacks the scalar properties x"),
        ("noface", header[:7] + ["end_header\n"], "no 'face' element (a point cloud?)"),
        ("unknown", header[:3] + ["elemnt vertex 6\n"] + header[4:], "line 4: unknown PLY header line 'elemnt'"),
    ]:
        message = _error(_write_lines(tmp_path, f"{name}.ply", lines if name == "noend" else lines + body))
        assert fault in message, message
    cut = _write_lines(tmp_path, "cut.ply", header[:6])
    assert "file ends inside the PLY header (no 'end_header' line" in _error(cut)
