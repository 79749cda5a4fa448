"""Damaged mesh files (hypothesis): every read is a named error or exactly what the file says.

Small valid meshes are written as OBJ, OFF, PLY (ascii, binary little and big endian) and STL
(ASCII and binary, one or two solids), then truncated, cut, overwritten or extended at a random
position. The property checked, per format:

* **Counted formats** (OFF, PLY, STL): :func:`read_mesh` raises ``MeshDataError`` naming the
  file, or returns a mesh with the original vertex and face counts in which every vertex and
  face whose bytes are intact is the original one at its original place (a damaged number may
  read as another number: nothing can tell). Damage to a header (which states counts and
  types) leaves only two outcomes: an error or the original mesh.
* **OBJ**, which states no counts (a damaged ``v`` line may rightly shift every later index):
  the reader agrees with :func:`reference_obj`, a slow, literal reading of the grammar that
  :mod:`meshae.datasets.readers` documents — both refuse, or both give the same mesh.
* Changes that alter nothing (trailing whitespace cut, a space widened, a blank line added in
  a text file, bytes replaced by themselves) give the original mesh, never an error.
"""

from __future__ import annotations

import re
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dataset_files import join_segments, obj_segments, off_segments, ply_segments, stl_segments
from meshae.datasets.readers import FLOAT32_MAX, fan_triangulate, read_mesh
from meshae.errors import MeshDataError

FUZZ = settings(max_examples=50, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])

# Replacement bytes: random ones, and those that mean something to some format.
SPECIAL = [
    b"", b" ", b"\t", b"\n", b"\r", b"\r\n", b"\n\n", b"#", b"\\", b"\\\n", b"/", b"-", b"+", b".", b"e", b"0",
    b"1", b"7", b"_", b"nan", b"inf", b"1e39", b"99999999999999999999", b"\x00", b"\xff", b"x", b"v", b"f",
    b"3 ", b" 3", b"\n3 0 1 2\n", b"\nv 1 2 3\n", b"\nf 1 2 3\n", b"vertex", b"solid", b"endsolid",
]  # fmt: skip
TEXT_FORMATS = {"obj", "off", "ply", "stl"}


# ------------------------------------------------------------------------------------------
# Meshes and files
# ------------------------------------------------------------------------------------------


@st.composite
def meshes(draw, triangles_only: bool = False, max_vertices: int = 8):
    """A few vertices (float32-exact coordinates, so every format stores them exactly) and
    polygons of 3 to 5 corners (indices may repeat: degenerate faces are valid data).

    Sizes and the scale are drawn by hypothesis, the values from a drawn seed (drawing every
    coordinate through hypothesis costs more time than reading the file)."""
    n = draw(st.integers(3, max_vertices))
    arities = draw(st.lists(st.integers(3, 3 if triangles_only else 5), min_size=1, max_size=5))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    scale = draw(st.sampled_from([1.0, 1e-3, 1e4, 1e30]))
    vertices = (rng.standard_normal((n, 3)) * scale).astype(np.float32).astype(np.float64)
    vertices[rng.random((n, 3)) < 0.2] = 0.0
    polygons = [rng.integers(0, n, size=k).tolist() for k in arities]
    return vertices, polygons


def _triangles(polygons) -> list[list[list[int]]]:
    return [fan_triangulate(np.array([p])).tolist() for p in polygons]


@st.composite
def files(draw, fmt: str):
    """``(segments, expected)``: a file of format ``fmt`` as labelled segments, and what it holds:
    ``(vertices, polygons)``, or for STL the corners ``(m, 3, 3)`` of its facets in order."""
    if fmt.startswith("stl"):
        parts = [draw(meshes(triangles_only=True)) for _ in range(draw(st.integers(1, 2)))]
        parts = [(v, np.array(p)) for v, p in parts]
        segments = stl_segments(parts, binary=fmt == "stl-binary")
        return segments, np.concatenate([v[f] for v, f in parts])
    vertices, polygons = draw(meshes())
    if fmt == "obj":
        flags = {k: draw(st.booleans()) for k in ("interleave", "relative", "extras", "continuation")}
        segments = obj_segments(vertices, polygons, **flags)
    elif fmt == "off":
        segments = off_segments(vertices, polygons, counts_on_header=draw(st.booleans()), comments=draw(st.booleans()))
    else:
        binary = {"ply": None, "ply-le": "<", "ply-be": ">"}[fmt]
        segments = ply_segments(
            vertices, polygons, binary=binary, face_texcoords=draw(st.booleans()), vertex_normals=draw(st.booleans())
        )
    return segments, (vertices, polygons)


@st.composite
def damages(draw, size: int):
    """``(a, b, new)``: replace bytes ``[a, b)`` by ``new`` — a cut, an overwrite, an insertion,
    or (``b == size``, ``new == b""``) a truncation, often near the end of the file."""
    kind = draw(st.sampled_from(["truncate", "truncate-end", "replace", "replace"]))
    if kind == "truncate":
        return draw(st.integers(0, size)), size, b""
    if kind == "truncate-end":
        return max(0, size - draw(st.integers(0, 12))), size, b""
    a = draw(st.integers(0, size))
    b = min(size, a + draw(st.integers(0, 4)))
    return a, b, draw(st.one_of(st.sampled_from(SPECIAL), st.binary(max_size=3)))


def _damaged(segments, a: int, b: int) -> set[tuple[str, int]]:
    """Segments whose bytes, or whose neighbouring bytes (a cut joins them), the damage touches."""
    hit, start = set(), 0
    for what, number, data in segments:
        end = start + len(data)
        if start < b + 1 and a - 1 < end:
            hit.add((what, number))
        start = end
    return hit


def _neutral(fmt: str, data: bytes, a: int, b: int, new: bytes) -> bool:
    """Whether the damage changes nothing the format gives meaning to."""
    if data[:a] + new + data[b:] == data:
        return True
    if fmt not in TEXT_FORMATS:
        return False
    if b == len(data) and not new and not data[a:].strip():
        return True  # only trailing whitespace cut
    old = data[a:b]
    if old and new and not old.strip(b" \t") and not new.strip(b" \t"):
        return True  # blanks replaced by blanks, within a line
    after_newline = data[a - 1 : a] == b"\n" and data[a - 2 : a] != b"\\\n"
    return a == b and new in (b"\n", b"\r\n") and after_newline  # a blank line added


def _read(path: Path):
    """The mesh, or None for a MeshDataError that names the file; anything else fails the test."""
    try:
        return read_mesh(path)
    except MeshDataError as err:
        assert str(path) in str(err), f"the error does not name the file: {err}"
        return None


# ------------------------------------------------------------------------------------------
# The reference OBJ reading
# ------------------------------------------------------------------------------------------

_FLOAT = re.compile(rb"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|[+-]?(?:nan|inf|infinity)", re.IGNORECASE)
_CORNER = re.compile(rb"([+-]?\d+)(?:/[+-]?\d+(?:/[+-]?\d+)?|//[+-]?\d+)?")
_OBJ_OTHER = set(
    b"vt vn vp l p g o s mg usemtl mtllib maplib usemap cstype deg bmat step curv curv2 surf parm trim hole scrv "
    b"sp end con bevel c_interp d_interp lod shadow_obj trace_obj ctech stech call csh".split()
)


def reference_obj(data: bytes):
    """``(vertices, triangles)`` as the documented OBJ grammar reads ``data``, or None if invalid.

    Written for clarity, line by line: continuation lines joined (the ``\\`` becomes a space),
    ``#`` comments cut, ``v`` with 3, 4, 6 or 7 decimal numbers (x y z finite within float32),
    ``f`` with 3 or more corners whose vertex index is 1-based or counts back from the vertices
    defined so far, other OBJ statements skipped, anything else invalid; faces fanned.
    """
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    if b"\x00" in data:
        return None
    logical, pending = [], None
    for line in data.splitlines():
        continued = line.rstrip().endswith(b"\\")
        piece = line.rstrip()[:-1] if continued else line
        pending = piece if pending is None else pending + b" " + piece
        if not continued:
            logical.append(pending)
            pending = None
    if pending is not None:
        logical.append(pending)
    vertices, polygons = [], []
    for line in logical:
        tokens = line.split(b"#")[0].split()
        if not tokens:
            continue
        if tokens[0] == b"v":
            values = tokens[1:]
            if len(values) not in (3, 4, 6, 7) or not all(_FLOAT.fullmatch(t) for t in values):
                return None
            xyz = [float(t) for t in values[:3]]
            if not all(abs(x) <= FLOAT32_MAX for x in xyz):
                return None
            vertices.append(xyz)
        elif tokens[0] == b"f":
            if len(tokens) < 4:
                return None
            polygon = []
            for token in tokens[1:]:
                match = _CORNER.fullmatch(token)
                if match is None or int(match.group(1)) == 0:
                    return None
                i = int(match.group(1))
                i = i - 1 if i > 0 else len(vertices) + i
                if i < 0:
                    return None
                polygon.append(i)
            polygons.append(polygon)
        elif tokens[0] not in _OBJ_OTHER:
            return None
    if not vertices or not polygons or any(i >= len(vertices) for p in polygons for i in p):
        return None
    return np.array(vertices, dtype=np.float64), np.array([t for ts in _triangles(polygons) for t in ts])


# ------------------------------------------------------------------------------------------
# The property
# ------------------------------------------------------------------------------------------


def _same(mesh, other) -> None:
    np.testing.assert_array_equal(mesh.vertices, other.vertices)
    np.testing.assert_array_equal(mesh.faces, other.faces)


def _check_counted(mesh, original, expected, damaged, stl: bool) -> None:
    """A damaged read of a counted format: intact elements where they were, counts unchanged.

    Damage to header lines alone must leave the original mesh. STL counts facets only per
    solid (ASCII: not at all), so a cut that removes whole solids leaves a valid, smaller file:
    there the facets before and after the damage must be the original ones, and no more
    facets than the original's may come back.
    """
    assert (np.abs(mesh.vertices) <= FLOAT32_MAX).all(), "a coordinate beyond float32 was returned"
    if damaged and all(what == "header" for what, _ in damaged) and not stl:
        _same(mesh, original)
        return
    if stl:
        got, want = mesh.vertices[mesh.faces], expected  # facet corners: STL has no vertex list
        per_face = [[i] for i in range(len(want))]
    else:
        vertices, polygons = expected
        assert mesh.n_vertices == len(vertices)
        intact = [i for i in range(len(vertices)) if ("vertex", i) not in damaged]
        np.testing.assert_array_equal(mesh.vertices[intact], vertices[intact])
        per_face = _triangles(polygons)
        got, want = mesh.faces, np.array([t for ts in per_face for t in ts])
    bad = sorted(j for what, j in damaged if what == "face")
    first, last = (bad[0], bad[-1]) if bad else (len(per_face), len(per_face) - 1)
    head = sum(len(ts) for ts in per_face[:first])
    tail = sum(len(ts) for ts in per_face[last + 1 :])
    if stl:
        assert head + tail <= len(got) <= len(want)
    else:
        assert len(got) == len(want)
    np.testing.assert_array_equal(got[:head], want[:head])
    np.testing.assert_array_equal(got[len(got) - tail :], want[len(want) - tail :])


@pytest.mark.parametrize("fmt", ["obj", "off", "ply", "ply-le", "ply-be", "stl", "stl-binary"])
@FUZZ
@given(data=st.data())
def test_damaged_files_read_as_a_named_error_or_as_what_they_say(fmt, data):
    segments, expected = data.draw(files(fmt), label="file")
    intact = join_segments(segments)
    a, b, new = data.draw(damages(len(intact)), label="damage")
    damaged_bytes = intact[:a] + new + intact[b:]
    suffix = "." + fmt.split("-")[0]
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder, "intact" + suffix)
        path.write_bytes(intact)
        original = read_mesh(path)
        path = Path(folder, "damaged" + suffix)
        path.write_bytes(damaged_bytes)
        mesh = _read(path)
    if fmt.startswith("stl"):
        np.testing.assert_array_equal(original.vertices[original.faces], expected)
    else:
        np.testing.assert_array_equal(original.vertices, expected[0])
        np.testing.assert_array_equal(original.faces, np.array([t for ts in _triangles(expected[1]) for t in ts]))
    if _neutral(fmt, intact, a, b, new):
        assert mesh is not None, "a change that alters nothing was refused"
        _same(mesh, original)
    elif fmt == "obj":
        reference = reference_obj(damaged_bytes)
        assert (mesh is None) == (reference is None), f"reader {'refused' if mesh is None else 'accepted'}, " \
            f"the reference {'refused' if reference is None else 'accepted'} {damaged_bytes!r}"
        if mesh is not None:
            np.testing.assert_array_equal(mesh.vertices, reference[0])
            np.testing.assert_array_equal(mesh.faces, reference[1])
    elif mesh is not None:
        _check_counted(mesh, original, expected, _damaged(segments, a, b), fmt.startswith("stl"))


@settings(FUZZ, max_examples=25)
@given(data=st.data())
def test_obj_reference_agrees_on_intact_variants(data):
    """The OBJ writer's variants (interleaved, relative, continuations, extras) read the same."""
    segments, (vertices, polygons) = data.draw(files("obj"))
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder, "m.obj")
        path.write_bytes(join_segments(segments))
        mesh = read_mesh(path)
    np.testing.assert_array_equal(mesh.vertices, vertices)
    np.testing.assert_array_equal(mesh.faces, np.array([t for ts in _triangles(polygons) for t in ts]))
    reference = reference_obj(join_segments(segments))
    np.testing.assert_array_equal(reference[1], mesh.faces)


# ------------------------------------------------------------------------------------------
# Edits of one record, each with an exact expected outcome
# ------------------------------------------------------------------------------------------

GOOD_NUMBERS = [b"7", b"-.5", b"+3.", b"1E5", b"0.0", b"-0", b"3.4028234663852886e+38"]
BAD_NUMBERS = [b"1e39", b"-1e39", b"nan", b"inf", b"-Infinity", b"1_0", b"0x1", b"1.2.3", b"1e", b"--1", b"1,5", b""]
BAD_INDICES = [b"99999999999999999999", b"1.5", b"1_0", b"x", b"0x1", b"1e2"]


def _tokens(data: bytes) -> list[tuple[int, int]]:
    """Spans of the whitespace-separated tokens of one segment (OBJ comments and '\\' left out)."""
    spans = []
    for match in re.finditer(rb"[^ \t\r\n]+", data):
        if match.group() == b"#":
            break
        if match.group() != b"\\":
            spans.append(match.span())
    return spans


@pytest.mark.parametrize("fmt", ["obj", "off", "ply", "stl"])
@FUZZ
@given(data=st.data())
def test_edited_records_read_as_the_edit_or_as_an_error(fmt, data):
    """One value, index, corner count or line changed: the mesh says exactly that, or an error."""
    segments, expected = data.draw(files(fmt), label="file")
    kinds = ["value", "bad-value", "drop-line"] + ([] if fmt == "stl" else ["index", "bad-index", "count"])
    kind = data.draw(st.sampled_from(kinds), label="edit")
    starts = np.cumsum([0] + [len(d) for _, _, d in segments])
    vertex_segments = [s for s, (what, _, _) in enumerate(segments) if what == "vertex"]
    face_segments = [s for s, (what, _, _) in enumerate(segments) if what == "face"]
    stl = fmt == "stl"
    if stl:
        corners = expected.copy()
        s = data.draw(st.sampled_from(face_segments))
        q, c = data.draw(st.integers(0, 2)), data.draw(st.integers(0, 2))
        token = _tokens(segments[s][2])[[8, 12, 16][q] + c]
    else:
        vertices, polygons = expected[0].copy(), [list(p) for p in expected[1]]
        first = 1 if fmt == "obj" else 0  # the OBJ keyword 'v' / 'f' comes first
        if kind in ("value", "bad-value"):
            s = data.draw(st.sampled_from(vertex_segments))
            c = data.draw(st.integers(0, 2))
            token = _tokens(segments[s][2])[first + c]
        else:
            s = data.draw(st.sampled_from(face_segments))
            j = segments[s][1]
            c = data.draw(st.integers(0, len(polygons[j]) - 1))
            token = _tokens(segments[s][2])[0 if kind == "count" else 1 + c]  # after the count or the keyword
    a, b = int(starts[s] + token[0]), int(starts[s] + token[1])
    error = True
    if kind == "value":
        new = data.draw(
            st.one_of(
                st.sampled_from(GOOD_NUMBERS),
                st.floats(-FLOAT32_MAX, FLOAT32_MAX, allow_nan=False).map(lambda x: repr(x).encode()),
            )
        )
        if stl:
            corners[segments[s][1], q, c] = float(new)
        else:
            vertices[segments[s][1], c] = float(new)
        error = False
    elif kind == "bad-value":
        new = data.draw(st.sampled_from(BAD_NUMBERS))
    elif kind == "drop-line":
        line = data.draw(st.sampled_from([s for s in vertex_segments + face_segments]))
        lines = segments[line][2].splitlines(keepends=True)
        k = data.draw(st.integers(0, len(lines) - 1))  # an STL facet has 7 lines: drop one
        a = int(starts[line]) + sum(len(x) for x in lines[:k])
        b, new = a + len(lines[k]), b""
        error = fmt != "obj"  # OBJ has no counts: see the reference below
    elif kind == "index":
        n = len(vertices)
        target = data.draw(st.integers(0, n - 1))
        seen = sum(1 for t in vertex_segments if t < s)
        relative = fmt == "obj" and target < seen and data.draw(st.booleans())
        new = str(target - seen if relative else target + (fmt == "obj")).encode()
        polygons[segments[s][1]][c] = target
        error = False
    elif kind == "bad-index":
        n = len(vertices)
        seen = sum(1 for t in vertex_segments if t < s)
        extra = [b"0", str(n + 1).encode(), str(-seen - 1).encode()] if fmt == "obj" else [b"-1", str(n).encode(), b""]
        new = data.draw(st.sampled_from(BAD_INDICES + extra))
    else:  # "count": a PLY/OFF corner count that disagrees with the indices that follow
        k = len(polygons[segments[s][1]])
        new = str(k + data.draw(st.sampled_from([-2, -1, 1, 2]))).encode()
    intact = join_segments(segments)
    edited = intact[:a] + new + intact[b:]
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder, "edited." + fmt)
        path.write_bytes(edited)
        mesh = _read(path)
    if fmt == "obj":  # the reference reading agrees in every case, and with the exact edit where known
        reference = reference_obj(edited)
        assert (mesh is None) == (reference is None), f"reader and reference disagree on {edited!r}"
        if mesh is not None:
            np.testing.assert_array_equal(mesh.vertices, reference[0])
            np.testing.assert_array_equal(mesh.faces, reference[1])
        if kind == "drop-line":
            return
    if error:
        assert mesh is None, f"{kind} edit {intact[a:b]!r} -> {new!r} was not refused"
    elif stl:
        np.testing.assert_array_equal(mesh.vertices[mesh.faces], corners)
    else:
        assert mesh is not None, f"{kind} edit {intact[a:b]!r} -> {new!r} was refused"
        np.testing.assert_array_equal(mesh.vertices, vertices)
        np.testing.assert_array_equal(mesh.faces, np.array([t for ts in _triangles(polygons) for t in ts]))
