"""Writers of small mesh files in every supported format, for the dataset tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def write_obj(path: Path, vertices: np.ndarray, polygons: list[list[int]] | np.ndarray) -> Path:
    lines = ["# test mesh"] + [f"v {x!r} {y!r} {z!r}" for x, y, z in np.asarray(vertices, dtype=float).tolist()]
    lines += ["f " + " ".join(str(int(i) + 1) for i in poly) for poly in polygons]
    path.write_text("\n".join(lines) + "\n")
    return path


def write_off(path: Path, vertices: np.ndarray, polygons: list[list[int]] | np.ndarray) -> Path:
    lines = ["OFF", f"{len(vertices)} {len(polygons)} 0"]
    lines += [f"{x!r} {y!r} {z!r}" for x, y, z in np.asarray(vertices, dtype=float).tolist()]
    lines += [f"{len(poly)} " + " ".join(str(int(i)) for i in poly) for poly in polygons]
    path.write_text("\n".join(lines) + "\n")
    return path


def write_ply_ascii(path: Path, vertices: np.ndarray, polygons: list[list[int]] | np.ndarray) -> Path:
    header = ["ply", "format ascii 1.0", f"element vertex {len(vertices)}", "property double x",
              "property double y", "property double z", f"element face {len(polygons)}",
              "property list uchar int vertex_indices", "end_header"]
    lines = header + [f"{x!r} {y!r} {z!r}" for x, y, z in np.asarray(vertices, dtype=float).tolist()]
    lines += [f"{len(poly)} " + " ".join(str(int(i)) for i in poly) for poly in polygons]
    path.write_text("\n".join(lines) + "\n")
    return path


def write_ply_binary(path: Path, vertices: np.ndarray, faces: np.ndarray) -> Path:
    import trimesh

    mesh = trimesh.Trimesh(np.asarray(vertices, dtype=float), np.asarray(faces), process=False)
    path.write_bytes(mesh.export(file_type="ply", encoding="binary"))
    return path


def write_stl(path: Path, vertices: np.ndarray, faces: np.ndarray) -> Path:
    import trimesh

    mesh = trimesh.Trimesh(np.asarray(vertices, dtype=float), np.asarray(faces), process=False)
    path.write_bytes(mesh.export(file_type="stl"))
    return path


def grid_mesh(nx: int = 4, ny: int = 3, seed: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A triangulated ``nx x ny`` grid; vertices numbered in order of first use by the faces."""
    x, y = np.meshgrid(np.arange(nx + 1, dtype=float), np.arange(ny + 1, dtype=float), indexing="ij")
    vertices = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], axis=1)
    if seed is not None:
        vertices[:, 2] = np.random.default_rng(seed).normal(size=x.size)
    idx = np.arange(x.size).reshape(nx + 1, ny + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    # Renumber vertices by first appearance so that STL (no shared vertices) merges back identically.
    order = np.unique(faces.ravel(), return_index=True)[1]
    first_use = faces.ravel()[np.sort(order)]
    rank = np.empty(len(vertices), dtype=np.int64)
    rank[first_use] = np.arange(len(first_use))
    return vertices[first_use], rank[faces]


# --------------------------------------------------------------------------------------------
# Files as labelled segments: what each byte range of a file describes, for the damage tests.
# A segment is (what, number, bytes) with what in "header", "vertex", "face" or "other".
# --------------------------------------------------------------------------------------------

Segment = tuple[str, int, bytes]


def _num(x: float) -> str:
    return repr(float(x))


def join_segments(segments: list[Segment]) -> bytes:
    return b"".join(data for _, _, data in segments)


def write_segments(path: Path, segments: list[Segment]) -> Path:
    path.write_bytes(join_segments(segments))
    return path


def obj_segments(
    vertices, polygons, *, interleave: bool = False, relative: bool = False, extras: bool = False,
    continuation: bool = False,
) -> list[Segment]:
    """An OBJ file: ``interleave`` writes each vertex just before the first face using it,
    ``relative`` writes every other corner as a negative index (counted from the vertices
    written so far), ``extras`` adds vt/vn/g/o/usemtl/s statements, ``v/vt/vn`` corners and
    comments, ``continuation`` splits each face line with a ``\\`` continuation."""
    vertices = np.asarray(vertices, dtype=float)
    segments: list[Segment] = [("other", 0, b"# test mesh\n")]
    if extras:
        statements = b"mtllib test.mtl\no part\nvt 0 0\nvt 1 0\nvn 0 0 1\ng left right\nusemtl red\ns off\n"
        segments.append(("other", 0, statements))
    written = 0

    def vertex_line(i):
        x, y, z = vertices[i]
        comment = f"  # vertex {i}" if extras and i % 3 == 0 else ""
        return ("vertex", i, f"v {_num(x)} {_num(y)} {_num(z)}{comment}\n".encode())

    for j, poly in enumerate(polygons):
        if interleave:
            while written <= max(poly):
                segments.append(vertex_line(written))
                written += 1
        elif j == 0:
            segments += [vertex_line(i) for i in range(len(vertices))]
            written = len(vertices)
        corners = []
        for c, i in enumerate(poly):
            index = str(i - written) if relative and (c + j) % 2 == 0 else str(i + 1)
            corners.append(f"{index}/{1 + c % 2}/1" if extras else index)
        line = "f " + " ".join(corners[:-1]) + (" \\\n  " if continuation else " ") + corners[-1] + "\n"
        segments.append(("face", j, line.encode()))
    while written < len(vertices):
        segments.append(vertex_line(written))
        written += 1
    return segments


def off_segments(vertices, polygons, *, counts_on_header: bool = False, comments: bool = False) -> list[Segment]:
    """An OFF file; ``comments`` adds whitespace and a comment before ``OFF`` and comment lines."""
    segments: list[Segment] = []
    if comments:
        segments.append(("other", 0, b"\n  # written by a test\n \t\n"))
    counts = f"{len(vertices)} {len(polygons)} 0"
    segments.append(("header", 0, f"OFF {counts}\n".encode() if counts_on_header else f"OFF\n{counts}\n".encode()))
    for i, (x, y, z) in enumerate(np.asarray(vertices, dtype=float)):
        segments.append(("vertex", i, f"{_num(x)} {_num(y)} {_num(z)}\n".encode()))
        if comments and i == 0:
            segments.append(("other", 0, b"# the faces follow the vertices\n"))
    for j, poly in enumerate(polygons):
        segments.append(("face", j, (f"{len(poly)} " + " ".join(str(int(i)) for i in poly) + "\n").encode()))
    return segments


def _texcoords(j: int, k: int) -> list[float]:
    return [round(0.125 * ((j + c) % 8), 3) for c in range(2 * k)]


def ply_segments(
    vertices, polygons, *, binary: str | None = None, face_texcoords: bool = False, vertex_normals: bool = False
) -> list[Segment]:
    """A PLY file, ascii or binary (``binary="<"`` or ``">"``): double x y z (and float normals
    with ``vertex_normals``), faces as ``list uchar int vertex_indices`` (followed by MeshLab's
    ``list uchar float texcoord``, 2 values per corner, with ``face_texcoords``)."""
    vertices = np.asarray(vertices, dtype=float)
    fmt = {None: "ascii", "<": "binary_little_endian", ">": "binary_big_endian"}[binary]
    header = ["ply", f"format {fmt} 1.0", "comment written by a test", f"element vertex {len(vertices)}",
              "property double x", "property double y", "property double z"]
    if vertex_normals:
        header += ["property float nx", "property float ny", "property float nz"]
    header += [f"element face {len(polygons)}", "property list uchar int vertex_indices"]
    if face_texcoords:
        header += ["property list uchar float texcoord"]
    header += ["end_header"]
    segments: list[Segment] = [("header", 0, ("\n".join(header) + "\n").encode())]
    for i, (x, y, z) in enumerate(vertices):
        if binary:
            data = np.array([x, y, z], dtype=binary + "f8").tobytes()
            if vertex_normals:
                data += np.array([0, 0, 1], dtype=binary + "f4").tobytes()
        else:
            data = (f"{_num(x)} {_num(y)} {_num(z)}" + (" 0 0 1" if vertex_normals else "") + "\n").encode()
        segments.append(("vertex", i, data))
    for j, poly in enumerate(polygons):
        k = len(poly)
        if binary:
            data = bytes([k]) + np.asarray(poly, dtype=binary + "i4").tobytes()
            if face_texcoords:
                data += bytes([2 * k]) + np.asarray(_texcoords(j, k), dtype=binary + "f4").tobytes()
        else:
            line = f"{k} " + " ".join(str(int(i)) for i in poly)
            if face_texcoords:
                line += f" {2 * k} " + " ".join(repr(t) for t in _texcoords(j, k))
            data = (line + "\n").encode()
        segments.append(("face", j, data))
    return segments


def stl_segments(parts: list[tuple[np.ndarray, np.ndarray]], *, binary: bool = False) -> list[Segment]:
    """An STL file holding one solid per ``(vertices, triangles)`` part, ASCII or binary (one
    binary STL per part, concatenated). Facets are numbered across parts."""
    segments: list[Segment] = []
    facet = 0
    for p, (vertices, faces) in enumerate(parts):
        corners = np.asarray(vertices, dtype=float)[np.asarray(faces)]
        if binary:
            header = f"part {p}".encode().ljust(80, b" ") + np.uint32(len(faces)).astype("<u4").tobytes()
            segments.append(("header", p, header))
        else:
            segments.append(("header", p, f"solid part{p}\n".encode()))
        for tri in corners:
            if binary:
                record = np.zeros(1, dtype=[("n", "<f4", (3,)), ("c", "<f4", (3, 3)), ("a", "<u2")])
                record["c"] = tri
                data = record.tobytes()
            else:
                lines = ["  facet normal 0 0 1", "    outer loop"]
                lines += [f"      vertex {_num(x)} {_num(y)} {_num(z)}" for x, y, z in tri]
                data = ("\n".join(lines + ["    endloop", "  endfacet"]) + "\n").encode()
            segments.append(("face", facet, data))
            facet += 1
        if not binary:
            segments.append(("header", p, f"endsolid part{p}\n".encode()))
    return segments
