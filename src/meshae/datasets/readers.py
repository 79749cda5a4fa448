"""Reading triangle meshes from OBJ, PLY (ascii and binary), OFF and STL files (§2.1).

:func:`read_mesh` returns a :class:`~meshae.geometry.mesh.Mesh` whose vertices are in **file
order** and whose faces are triangles: quads and larger polygons are split into a fan around
their first corner, ``(v0, v1, v2), (v0, v2, v3), ...`` (Definition 1 of §2.1 needs triangles;
see :func:`fan_triangulate` for the corner order of quads).
:func:`read_sequence` reads the frames of one connectivity (a motion sequence such as GALLOP,
or a collection in 1-to-1 correspondence such as FAUST) into ``(faces, vertices (T, n, 3))``.

Which library reads which format, and why:

* **PLY, STL** — ``trimesh`` (``process=False, maintain_order=True``: no merging, no
  reordering). PLY polygons are re-fanned from the face lists trimesh keeps in its raw data,
  because trimesh's own triangle order differs between all-quad and mixed files. STL stores
  three separate corners per facet and no shared vertices, so the
  corners are merged here when they coincide exactly, numbered in order of first appearance
  (without this an STL "mesh" has no connectivity at all).
* **OBJ** — a small numpy reader in this module. trimesh keeps the order of plain OBJ files
  (checked: the GALLOP horse ``0001.obj`` gives its 8,431 vertices in file order), but it
  splits a file into several geometries when it uses ``o``/``usemtl`` groups, and then neither
  the vertex order nor the count of the file survive; it also drops all vertices of a file
  without faces and raises a bare ``IndexError`` for an out-of-range face index. Meshes with
  1-to-1 vertex correspondence need the file's exact order, so OBJ is parsed here: ``v`` lines
  (first three numbers), ``f`` lines (``i``, ``i/j``, ``i//k``, ``i/j/k`` and negative relative
  indices); every other line is ignored.
* **OFF** — a small numpy reader as well: trimesh 4.5 fails on OFF files that mix triangles
  with larger polygons (a numpy-2 string-multiply error), and such files are common.

Every fault raises :class:`~meshae.errors.MeshDataError` naming the file: missing file, empty
file, unknown extension or unparsable content, NaN/inf coordinates, face indices out of range,
no faces (the last three via :func:`meshae.geometry.mesh.validate_arrays`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from meshae.errors import MeshDataError
from meshae.geometry.mesh import Mesh, validate_arrays

MESH_EXTENSIONS = (".obj", ".ply", ".off", ".stl")


def fan_triangulate(polygons: np.ndarray) -> np.ndarray:
    """Split ``(m, k)`` polygons (all of arity ``k >= 3``) into ``(m * (k - 2), 3)`` triangles.

    The fan around the first corner keeps the polygon's orientation; the triangles of one
    polygon are consecutive, polygons stay in input order. A quad ``(a, b, c, d)`` gives
    ``(a, b, c), (c, d, a)``: the fan's triangles with the second one's corners rotated, as
    trimesh writes quads (so faces agree with trimesh-made meshes, too).
    """
    polygons = np.asarray(polygons)
    k = polygons.shape[1]
    if k < 3:
        raise ValueError(f"polygons need at least 3 corners, got {k}")
    if k == 4:  # the fan's two triangles, the second one's corners rotated as trimesh does
        return polygons[:, [0, 1, 2, 2, 3, 0]].reshape(-1, 3)
    second = np.arange(1, k - 1)
    tris = np.stack(
        [np.broadcast_to(polygons[:, :1], (len(polygons), k - 2)), polygons[:, second], polygons[:, second + 1]],
        axis=-1,
    )
    return tris.reshape(-1, 3)


def _triangulate_mixed(rows: Sequence[Sequence[int]], source: Path) -> np.ndarray:
    """Fan-triangulate polygons of mixed arity, keeping the order of the input polygons."""
    if not rows:
        return np.zeros((0, 3), dtype=np.int64)
    arity = np.fromiter((len(r) for r in rows), dtype=np.int64, count=len(rows))
    if arity.min() < 3:
        bad = int(np.argmax(arity < 3))
        raise MeshDataError(f"face {bad} has {int(arity[bad])} corners; a face needs at least 3", source)
    # Triangles of polygon p come after those of polygons < p: offsets by the running count.
    offsets = np.concatenate([[0], np.cumsum(arity - 2)])
    triangles = np.empty((int(offsets[-1]), 3), dtype=np.int64)
    for k in np.unique(arity):  # one vectorised pass per arity (3, 4, ... : a handful)
        members = np.flatnonzero(arity == k)
        polys = np.array([rows[i] for i in members], dtype=np.int64)
        slots = (offsets[members][:, None] + np.arange(k - 2)[None, :]).reshape(-1)
        triangles[slots] = fan_triangulate(polys)
    return triangles


def _parse_floats(rows: list[list[str]], what: str, source: Path) -> np.ndarray:
    try:
        return np.array(rows, dtype=np.float64).reshape(len(rows), 3)
    except ValueError as err:
        raise MeshDataError(f"cannot read {what} coordinates as numbers ({err})", source) from None


def _read_obj(path: Path, text: str) -> tuple[np.ndarray, np.ndarray]:
    lines = text.splitlines()
    vertex_rows = [line.split()[1:4] for line in lines if line.startswith("v ") or line.startswith("v\t")]
    if any(len(row) < 3 for row in vertex_rows):
        raise MeshDataError("a 'v' line has fewer than 3 coordinates", path)
    vertices = _parse_floats(vertex_rows, "vertex", path) if vertex_rows else np.zeros((0, 3))
    n = len(vertex_rows)
    face_tokens = [line.split()[1:] for line in lines if line.startswith("f ") or line.startswith("f\t")]
    try:
        face_rows = [[int(token.split("/", 1)[0]) for token in tokens] for tokens in face_tokens]
    except ValueError as err:
        raise MeshDataError(f"cannot read an 'f' line as vertex indices ({err})", path) from None
    faces = _triangulate_mixed(face_rows, path)
    # OBJ indices are 1-based; negative ones count back from the last vertex defined so far.
    # (Relative indices are resolved against the final vertex count, which is what every
    # exporter that writes them produces: all 'v' lines first.)
    if (faces == 0).any():
        raise MeshDataError("face index 0 found; OBJ indices start at 1", path)
    return vertices, np.where(faces > 0, faces - 1, n + faces)


def _read_off(path: Path, text: str) -> tuple[np.ndarray, np.ndarray]:
    lines = [line.split("#", 1)[0].strip() for line in text.splitlines()]
    lines = [line for line in lines if line]
    header = lines[0].split()
    if not header[0].upper().endswith("OFF"):
        raise MeshDataError(f"OFF file must start with 'OFF', found {header[0]!r}", path)
    counts_tokens = header[1:] if len(header) > 1 else (lines[1].split() if len(lines) > 1 else [])
    body = lines[1:] if len(header) > 1 else lines[2:]
    try:
        n_vertices, n_faces = int(counts_tokens[0]), int(counts_tokens[1])
    except (IndexError, ValueError):
        raise MeshDataError("OFF header lacks the vertex and face counts", path) from None
    if len(body) < n_vertices + n_faces:
        raise MeshDataError(
            f"OFF header announces {n_vertices} vertices and {n_faces} faces, "
            f"but the file has only {len(body)} data lines",
            path,
        )
    vertex_rows = [line.split()[:3] for line in body[:n_vertices]]
    vertices = _parse_floats(vertex_rows, "vertex", path) if vertex_rows else np.zeros((0, 3))
    try:
        face_rows = []
        for line in body[n_vertices : n_vertices + n_faces]:
            tokens = line.split()
            k = int(tokens[0])
            face_rows.append([int(t) for t in tokens[1 : 1 + k]])
    except ValueError as err:
        raise MeshDataError(f"cannot read an OFF face line as indices ({err})", path) from None
    return vertices, _triangulate_mixed(face_rows, path)


def _read_with_trimesh(path: Path) -> tuple[np.ndarray, np.ndarray]:
    import trimesh

    try:
        loaded = trimesh.load(str(path), process=False, maintain_order=True)
    except Exception as err:  # trimesh raises assorted types for unparsable files
        raise MeshDataError(f"cannot parse as {path.suffix[1:].upper()} ({type(err).__name__}: {err})", path) from None
    if isinstance(loaded, trimesh.Scene):
        geometries = list(loaded.geometry.values())
        if not geometries:
            raise MeshDataError("file holds no geometry (no vertices, no faces)", path)
        if len(geometries) > 1:
            raise MeshDataError(f"file holds {len(geometries)} separate meshes; expected one", path)
        loaded = geometries[0]
    vertices = np.asarray(loaded.vertices, dtype=np.float64)
    faces = np.asarray(getattr(loaded, "faces", np.zeros((0, 3), dtype=np.int64)), dtype=np.int64)
    if path.suffix.lower() == ".ply":
        polygons = _ply_polygons(getattr(loaded, "metadata", {}))
        if isinstance(polygons, np.ndarray) and len(polygons):
            faces = polygons if polygons.shape[1] == 3 else fan_triangulate(polygons)
        elif isinstance(polygons, list):
            faces = _triangulate_mixed(polygons, path)
    if path.suffix.lower() == ".stl" and len(faces):
        vertices, faces = _merge_coincident(vertices, faces)
    return vertices, faces


def _ply_polygons(metadata: dict) -> np.ndarray | list | None:
    """The PLY face lists as written in the file, from trimesh's raw element data.

    trimesh triangulates polygons itself, and in an order that depends on the file (all-quad
    files give all first triangles, then all second ones); re-fanning the raw lists gives the
    same faces as the OBJ and OFF readers. Returns ``(m, k)`` int array, a list of lists for
    mixed arity, or ``None`` when the raw data is not available (then trimesh's faces are used).
    """
    data = metadata.get("_ply_raw", {}).get("face", {}).get("data")
    if data is None:
        return None
    if isinstance(data, np.ndarray) and data.dtype.names:
        name = next((n for n in ("vertex_indices", "vertex_index") if n in data.dtype.names), None)
        if name is None:
            return None
        column = data[name]
        return np.asarray(column["f1"] if column.dtype.names else column, dtype=np.int64).reshape(len(data), -1)
    if isinstance(data, dict):
        column = data.get("vertex_indices", data.get("vertex_index"))
        if column is None:
            return None
        column = np.asarray(column)
        if column.dtype == object:
            return [np.asarray(row, dtype=np.int64).tolist() for row in column]
        return column.astype(np.int64).reshape(len(column), -1)
    return None


def _merge_coincident(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge exactly coincident vertices, numbering them by first appearance."""
    _, first, inverse = np.unique(vertices, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)  # unique rows sorted by their first occurrence
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return vertices[first[order]], rank[inverse.reshape(-1)][faces]


def read_mesh(path: str | Path, name: str | None = None) -> Mesh:
    """Read one triangle mesh (OBJ, PLY, OFF or STL), vertices in file order, polygons fanned.

    Raises:
        MeshDataError: naming the file and the fault (missing, empty, unknown format, NaN or
            infinite coordinates, face index out of range, no faces, unparsable content).
    """
    path = Path(path)
    if not path.exists():
        raise MeshDataError("file not found", path)
    if not path.is_file():
        raise MeshDataError("not a file", path)
    suffix = path.suffix.lower()
    if suffix not in MESH_EXTENSIONS:
        raise MeshDataError(
            f"unknown mesh format {path.suffix or '(no extension)'!r}; supported: {', '.join(MESH_EXTENSIONS)}", path
        )
    raw = path.read_bytes()
    if not raw.strip():
        raise MeshDataError("file is empty", path)
    if suffix in (".obj", ".off"):
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError:
            raise MeshDataError(f"{suffix[1:].upper()} file is not text (binary content)", path) from None
        vertices, faces = (_read_obj if suffix == ".obj" else _read_off)(path, text)
    else:
        vertices, faces = _read_with_trimesh(path)
    if len(vertices) == 0 and len(faces) == 0:
        raise MeshDataError("file holds no vertices and no faces", path)
    vertices, faces = validate_arrays(vertices, faces.reshape(-1, 3), path)
    return Mesh(vertices, faces, name=path.stem if name is None else name, source=str(path))


def read_sequence(paths: Iterable[str | Path]) -> tuple[np.ndarray, np.ndarray]:
    """Read frames of one connectivity; return ``faces (m, 3)`` int64, ``vertices (T, n, 3)``.

    Raises:
        MeshDataError: for an unreadable frame (see :func:`read_mesh`), or naming the first
            frame whose vertex count or faces differ from those of the first frame.
        ValueError: if ``paths`` is empty.
    """
    paths = [Path(p) for p in paths]
    if not paths:
        raise ValueError("read_sequence needs at least one file")
    first = read_mesh(paths[0])
    frames = np.empty((len(paths), first.n_vertices, 3), dtype=np.float64)
    frames[0] = first.vertices
    for t, path in enumerate(paths[1:], start=1):
        mesh = read_mesh(path)
        if mesh.n_vertices != first.n_vertices:
            raise MeshDataError(
                f"frame has {mesh.n_vertices} vertices but the first frame {paths[0].name} has "
                f"{first.n_vertices}: all frames of a sequence must share one connectivity",
                path,
            )
        if mesh.faces.shape != first.faces.shape or not np.array_equal(mesh.faces, first.faces):
            detail = (
                f"{mesh.n_faces} faces vs {first.n_faces}"
                if mesh.faces.shape != first.faces.shape
                else f"face {int(np.argmax((mesh.faces != first.faces).any(axis=1)))} differs"
            )
            raise MeshDataError(
                f"frame connectivity differs from the first frame {paths[0].name} ({detail})", path
            )
        frames[t] = mesh.vertices
    return first.faces, frames
