"""Reading triangle meshes from OBJ, PLY (ascii and binary), OFF and STL files (§2.1), strictly.

:func:`read_mesh` returns a :class:`~meshae.geometry.mesh.Mesh` whose vertices are in **file
order** and whose faces are triangles: quads and larger polygons are split into a fan around
their first corner, ``(v0, v1, v2), (v0, v2, v3), ...`` (Definition 1 of §2.1 needs triangles;
see :func:`fan_triangulate` for the corner order of quads).
:func:`read_sequence` reads the frames of one connectivity (a motion sequence such as GALLOP,
or a collection in 1-to-1 correspondence such as FAUST) into ``(faces, vertices (T, n, 3))``.

**The guarantee**: the mesh returned is exactly the one the file describes, or
:class:`~meshae.errors.MeshDataError` is raised naming the file, the fault and, in a text file,
the line (in a binary file the element number). A damaged file must never come back as a
silently different mesh, so the readers check everything a file states about itself:

* **Counts.** OFF and PLY headers announce how many vertices and faces follow; exactly that
  many records must follow and nothing but whitespace after them (otherwise a missing vertex
  line turns the first face line into a vertex, a missing last face line drops a face).
  Binary PLY and binary STL must end exactly where their counts say.
* **Records.** Each record holds exactly the values its header declares: a PLY line one value
  per property (a list: its length, then that many values), an OFF vertex line the values its
  header keyword implies, an OFF face line its corner count, that many indices and 0, 3 or 4
  colour components (the same number on every face line). A face whose corner count disagrees
  with its indices is an error, never a triangle; faces need at least 3 corners.
* **Numbers.** Plain decimal ASCII (no ``_`` digit separators, no hex), read as written
  (float64, whatever float type a PLY header declares); integers that fit their declared type
  (64 bits at most: a 20-digit index is an error, not an ``OverflowError``); coordinates finite
  and within the float32 range (the prepared collections store float32, where a larger value
  would become inf); face indices within the vertex array.
* **OBJ statements.** Relative (negative) indices count back from the vertices read *so far*,
  at the line that uses them, so ``v`` blocks and ``f`` lines may interleave; a statement
  that is not OBJ is an error, because a damaged ``v`` or ``f`` keyword would otherwise drop a
  vertex or face and shift every later index.

Lenient where the formats are: lines end in ``\\n``, ``\\r\\n`` or ``\\r``; any ASCII whitespace
separates values, blank lines and a UTF-8 byte-order mark are skipped; OBJ and OFF take ``#``
comments anywhere, OFF whitespace or comments before its ``OFF`` keyword, OBJ ``\\``
line continuations; PLY elements and properties besides the vertex positions and face index
lists are read past (per-face texture coordinates as MeshLab writes them, colours, normals,
other elements), in ascii and binary; STL files may hold several solids (ASCII
``solid ... endsolid`` blocks, or binary STLs written one after another), read as one
multi-part mesh.

Why these are parsed here and not by ``trimesh`` or ``meshio``: the guarantee needs the record
structure, which those libraries do not check or do not expose. trimesh 5.2 (checked) loads an
ascii PLY that lacks a vertex line or its last face line without complaint, splits vertices by
per-face texture coordinates (6 vertices come back as 10, and the faces index the split
array), refuses binary PLY that mixes triangles and quads ("unexpected length"), triangulates
PLY polygons in a file-dependent order, splits OBJ files with ``o``/``usemtl`` groups into
several geometries and drops vertices without faces. Bulk values are converted with numpy:
text is split into tokens and lines in one pass (:func:`_tokenize`; OBJ, whose statements
differ per line, is classified line by line), binary PLY records are numpy views of runs of
equal layout (:func:`_ply_binary_lists`), STL corners are merged by one sort.

Format details:

* **OBJ** — ``v x y z`` (optionally ``w``, or an ``r g b`` colour: 3, 4, 6 or 7 values; only
  x y z are used) and ``f`` with corners ``v``, ``v/vt``, ``v//vn`` or ``v/vt/vn``, 1-based or
  negative; positive indices may refer to vertices defined later in the file (as common
  readers allow). Other OBJ statements (``vt``, ``vn``, ``g``, ``o``, ``usemtl``, ``l``, ...)
  are read past.
* **OFF** — header keyword ``OFF`` with the optional prefixes ``ST``, ``C``, ``N`` (texture
  coordinates, colour, normal per vertex; ``4OFF``, ``nOFF`` and binary OFF are refused),
  counts ``n_vertices n_faces [n_edges]`` on the header line or the next.
* **PLY** — ascii, binary little and big endian, version 1.0; elements ``vertex`` (scalar
  ``x``, ``y``, ``z``) and ``face`` (integer list ``vertex_indices`` or ``vertex_index``).
* **STL** — binary when the file's size is exactly what its facet count(s) say, ASCII when it
  begins with ``solid``; each facet's three corners are merged with the coincident corners of
  the same solid (exact equality), numbered in order of first appearance (an STL stores no
  shared vertices; without this it has no connectivity at all). Solids are not merged with
  each other, so touching parts stay separate parts.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Sequence

import numpy as np

from meshae.errors import MeshDataError
from meshae.geometry.mesh import Mesh, validate_arrays

MESH_EXTENSIONS = (".obj", ".ply", ".off", ".stl")
FLOAT32_MAX = float(np.finfo(np.float32).max)

_FLOAT_CHARS = b"0123456789+-.eEnNaAiIfFtTyY"  # digits, signs, point, exponent, nan/inf(inity)
_INT_CHARS = b"0123456789+-"
_COUNT = re.compile(rb"\+?\d+")  # a non-negative integer: element counts, list lengths
_BOM = b"\xef\xbb\xbf"

Locate = Callable[[int], "str | None"]  # item number -> "line 12" (text) or None (binary)


# ----------------------------------------------------------------------------------------------
# Polygons to triangles
# ----------------------------------------------------------------------------------------------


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
    return _fan(np.full(len(polygons), k, dtype=np.int64), polygons.reshape(-1))


def _fan(arity: np.ndarray, flat: np.ndarray) -> np.ndarray:
    """Fan-triangulate polygons of mixed arity given as corner counts and concatenated corners.

    Vectorised over all triangles at once; the same triangles, in the same order, as
    :func:`fan_triangulate` applied polygon by polygon (file order is kept).
    """
    arity = np.asarray(arity, dtype=np.int64)
    flat = np.asarray(flat, dtype=np.int64)
    if len(arity) == 0:
        return np.zeros((0, 3), dtype=np.int64)
    if (arity == 3).all():
        return flat.reshape(-1, 3)
    per_polygon = arity - 2
    polygon = np.repeat(np.arange(len(arity)), per_polygon)
    first_corner = np.cumsum(arity) - arity
    first_triangle = np.cumsum(per_polygon) - per_polygon
    j = np.arange(len(polygon)) - first_triangle[polygon] + 1  # 1 .. k-2 within its polygon
    start = first_corner[polygon]
    triangles = np.stack([flat[start], flat[start + j], flat[start + j + 1]], axis=1)
    second_of_quad = (arity[polygon] == 4) & (j == 2)  # (a, c, d) -> (c, d, a), as trimesh does
    triangles[second_of_quad] = triangles[second_of_quad][:, [1, 2, 0]]
    return triangles


# ----------------------------------------------------------------------------------------------
# Shared checks
# ----------------------------------------------------------------------------------------------


def _at(where: str | None, fault: str) -> str:
    return f"{where}: {fault}" if where else fault


def _show(token: bytes) -> str:
    text = token.decode("latin-1")
    return repr(text if len(text) <= 40 else text[:37] + "...")


_MAX_TOKEN = 100  # characters: no number is longer; a longer token is damage (and would bloat arrays)
_WHITE = np.zeros(256, dtype=bool)
_WHITE[list(b" \t\n\r\x0b\x0c")] = True  # what bytes.split() splits on
_COMMENT = re.compile(rb"#[^\r\n]*")


@dataclass
class _Lines:
    """The non-empty lines of a text, as arrays: every token, and per line its number, token count, first token."""

    tokens: np.ndarray  # (T,) bytes ("S") array of all tokens in order
    number: np.ndarray  # (L,) 1-based line numbers of the non-empty lines
    size: np.ndarray  # (L,) tokens per line
    first: np.ndarray  # (L,) index of the line's first token in ``tokens``

    def __len__(self) -> int:
        return len(self.number)

    def row(self, i: int) -> list[bytes]:
        return self.tokens[self.first[i] : self.first[i] + self.size[i]].tolist()


def _tokenize(text: bytes, path: Path, first_line: int = 1) -> _Lines:
    """Split a text into tokens and lines at once, with numpy on its bytes instead of a loop over lines.

    Lines end at ``\\n``, ``\\r\\n`` or ``\\r`` (as ``bytes.splitlines``); tokens are separated by
    ASCII whitespace (as ``bytes.split``), so ``text.split()`` gives the tokens and a byte mask
    their lines.
    """
    tokens = text.split()
    if not tokens:
        empty = np.zeros(0, dtype=np.int64)
        return _Lines(np.zeros(0, dtype="S1"), empty, empty, empty)
    a = np.frombuffer(text, dtype=np.uint8)
    white = _WHITE[a]
    lf, cr = a == 10, a == 13
    breaks = np.flatnonzero(lf | (cr & ~np.append(lf[1:], False)))  # "\r\n" breaks once, at its "\n"
    starts = np.flatnonzero(~white & np.insert(white[:-1], 0, True))  # where each token begins
    per_line = np.bincount(np.searchsorted(breaks, starts))  # line of a token: breaks before it
    lines = np.flatnonzero(per_line)
    size = per_line[lines]
    if max(map(len, tokens)) > _MAX_TOKEN:
        k = next(i for i, t in enumerate(tokens) if len(t) > _MAX_TOKEN)
        at = int(lines[np.searchsorted(np.cumsum(size), k, side="right")]) + first_line
        raise MeshDataError(
            f"line {at}: a value of {len(tokens[k])} characters ({_show(tokens[k])}) is not a number", path
        )
    return _Lines(np.array(tokens), lines + first_line, size, np.cumsum(size) - size)


def _spans(starts: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """The indices ``start, start + 1, ..., start + length - 1`` of every span, concatenated."""
    lengths = np.asarray(lengths, dtype=np.int64)
    offsets = np.cumsum(lengths) - lengths
    return np.repeat(np.asarray(starts, dtype=np.int64) - offsets, lengths) + np.arange(int(lengths.sum()))


def _token_array(tokens: Sequence[bytes]) -> np.ndarray:
    return np.array(tokens) if len(tokens) else np.zeros(0, dtype="S1")


def _numbers(tokens, integer: bool, what: str, path: Path, locate: Locate) -> np.ndarray:
    """Convert ASCII number tokens (a list, or a bytes array) in one numpy pass; name the first bad one.

    numpy converts with Python's ``float``/``int`` rules, which also take ``1_000``; the
    character check first keeps the syntax to plain decimal. An integer that does not fit
    64 bits is an error here (numpy would raise a bare ``OverflowError``).
    """
    dtype = np.int64 if integer else np.float64
    if len(tokens) == 0:
        return np.zeros(0, dtype=dtype)
    kind = "an integer" if integer else "a number"
    if not isinstance(tokens, np.ndarray):
        if max(map(len, tokens)) > _MAX_TOKEN:
            i = next(i for i, t in enumerate(tokens) if len(t) > _MAX_TOKEN)
            raise MeshDataError(_at(locate(i), f"{what} {_show(tokens[i])} is not {kind}"), path)
        tokens = np.array(tokens)
    allowed = _INT_CHARS if integer else _FLOAT_CHARS
    if tokens.tobytes().translate(None, allowed + b"\0"):  # "S" arrays pad with NUL; tokens hold none
        i = next(i for i, t in enumerate(tokens.tolist()) if t.translate(None, allowed))
        raise MeshDataError(_at(locate(i), f"{what} {_show(tokens[i])} is not {kind}"), path)
    try:
        return tokens.astype(dtype)
    except (ValueError, OverflowError):
        pass
    for i, token in enumerate(tokens.tolist()):  # the slow path, only to name the bad token
        try:
            value = int(token) if integer else float(token)
        except ValueError:
            raise MeshDataError(_at(locate(i), f"{what} {_show(token)} is not {kind}"), path) from None
        if integer and not -(2**63) <= value < 2**63:
            raise MeshDataError(_at(locate(i), f"{what} {_show(token)} is out of range (more than 64 bits)"), path)
    raise MeshDataError(f"cannot read the {what}s as numbers", path)


def _row_of(sizes: np.ndarray) -> Callable[[int], int]:
    """Map an index into concatenated per-row values back to its row."""
    ends = np.cumsum(sizes)
    return lambda k: int(np.searchsorted(ends, k, side="right"))


def _check_coordinates(vertices: np.ndarray, path: Path, locate: Locate) -> None:
    """Coordinates must be finite and representable as float32 (the collections' storage type)."""
    bad = ~(np.abs(vertices) <= FLOAT32_MAX).all(axis=1)  # NaN compares False: caught as well
    if bad.any():
        i = int(np.argmax(bad))
        row = vertices[i].tolist()
        if np.isfinite(vertices[i]).all():
            fault = f"vertex {i} has a coordinate beyond the float32 range (|x| > {FLOAT32_MAX:.8g}): {row}"
        else:
            fault = f"vertex {i} has NaN or infinite coordinates: {row}"
        raise MeshDataError(_at(locate(i), fault), path)


def _check_polygons(arity: np.ndarray, flat: np.ndarray, n_vertices: int, path: Path, locate: Locate) -> None:
    """Polygons need 3 corners or more, and 0-based indices within the vertex array."""
    if len(arity) and arity.min() < 3:
        face = int(np.argmax(arity < 3))
        raise MeshDataError(
            _at(locate(face), f"face {face} has {int(arity[face])} corners; a face needs at least 3"), path
        )
    bad = (flat < 0) | (flat >= n_vertices)
    if bad.any():
        pos = int(np.argmax(bad))
        face = _row_of(arity)(pos)
        raise MeshDataError(
            _at(
                locate(face),
                f"face indices out of range: face {face} has index {int(flat[pos])}, but there are "
                f"{n_vertices} vertices (valid indices 0..{n_vertices - 1})",
            ),
            path,
        )


def _text(raw: bytes, path: Path, fmt: str) -> bytes:
    """The bytes of a text format without a UTF-8 byte-order mark; NUL bytes mean binary content."""
    if raw.startswith(_BOM):
        raw = raw[len(_BOM) :]
    nul = raw.find(b"\x00")
    if nul >= 0:
        line = raw.count(b"\n", 0, nul) + 1
        raise MeshDataError(f"line {line}: NUL byte: not a text {fmt} file (binary content)", path)
    return raw


# ----------------------------------------------------------------------------------------------
# OBJ
# ----------------------------------------------------------------------------------------------

_OBJ_STATEMENTS = frozenset(
    b"vt vn vp l p g o s mg usemtl mtllib maplib usemap cstype deg bmat step curv curv2 surf parm "
    b"trim hole scrv sp end con bevel c_interp d_interp lod shadow_obj trace_obj ctech stech call csh".split()
)
_OBJ_CORNER = re.compile(rb"([+-]?\d+)(?:/[+-]?\d+(?:/[+-]?\d+)?|//[+-]?\d+)?")  # v, v/vt, v/vt/vn, v//vn
_OBJ_VERTEX_VALUES = (3, 4, 6, 7)  # x y z, x y z w, x y z r g b, x y z w r g b


def _join_continuations(lines: list[bytes]) -> tuple[list[bytes], list[int]]:
    """Join lines ending in ``\\`` with the next one (the backslash becomes a space).

    Returns the logical lines and the (1-based) file line each one starts on.
    """
    out: list[bytes] = []
    starts: list[int] = []
    pending: bytes | None = None
    for i, line in enumerate(lines):
        stripped = line.rstrip()
        more = stripped.endswith(b"\\")
        piece = stripped[:-1] if more else line
        if pending is None:
            pending = piece
            starts.append(i + 1)
        else:
            pending = pending + b" " + piece
        if not more:
            out.append(pending)
            pending = None
    if pending is not None:  # a continuation on the last line: nothing follows
        out.append(pending)
    return out, starts


def _read_obj(path: Path, raw: bytes) -> tuple[np.ndarray, np.ndarray]:
    """OBJ: statements in file order; face indices resolved against the vertices read so far."""
    raw = _text(raw, path, "OBJ")
    lines = raw.splitlines()
    if b"\\" in raw:
        lines, starts = _join_continuations(lines)
        line_no: Callable[[int], int] = starts.__getitem__
    else:
        line_no = lambda i: i + 1  # noqa: E731
    comments = b"#" in raw
    v_rows: list[list[bytes]] = []
    v_at: list[int] = []
    f_rows: list[list[bytes]] = []
    f_at: list[int] = []
    f_seen: list[int] = []  # vertices read before each face line: the base of relative indices
    for i, line in enumerate(lines):
        if comments:
            line = line.partition(b"#")[0]
        tokens = line.split()
        if not tokens:
            continue
        key = tokens[0]
        if key == b"v":
            v_rows.append(tokens)
            v_at.append(i)
        elif key == b"f":
            f_rows.append(tokens)
            f_at.append(i)
            f_seen.append(len(v_rows))
        elif key not in _OBJ_STATEMENTS:
            raise MeshDataError(
                f"line {line_no(i)}: unknown OBJ statement {_show(key)} (refused: a damaged 'v' or 'f' "
                "would drop a vertex or face and shift every later index)",
                path,
            )

    n = len(v_rows)
    sizes = np.fromiter((len(r) - 1 for r in v_rows), dtype=np.int64, count=n)
    bad = ~np.isin(sizes, _OBJ_VERTEX_VALUES)
    if bad.any():
        i = int(np.argmax(bad))
        raise MeshDataError(
            f"line {line_no(v_at[i])}: a 'v' line needs x y z (optionally w, or an r g b colour), "
            f"found {int(sizes[i])} values",
            path,
        )
    row = _row_of(sizes)
    values = _numbers(
        [t for r in v_rows for t in r[1:]], False, "vertex coordinate", path, lambda k: f"line {line_no(v_at[row(k)])}"
    )
    vertices = values[(np.cumsum(sizes) - sizes)[:, None] + np.arange(3)] if n else np.zeros((0, 3))
    _check_coordinates(vertices, path, lambda i: f"line {line_no(v_at[i])}")

    arity = np.fromiter((len(r) - 1 for r in f_rows), dtype=np.int64, count=len(f_rows))
    if len(arity) and arity.min() < 3:
        i = int(np.argmax(arity < 3))
        raise MeshDataError(f"line {line_no(f_at[i])}: a face needs at least 3 corners, found {int(arity[i])}", path)
    face = _row_of(arity)
    where = lambda k: f"line {line_no(f_at[face(k)])}"  # noqa: E731
    corners = [t for r in f_rows for t in r[1:]]
    if any(b"/" in t for t in corners):
        parts = []
        for k, token in enumerate(corners):
            match = _OBJ_CORNER.fullmatch(token)
            if match is None:
                raise MeshDataError(
                    f"{where(k)}: face corner {_show(token)} is not v, v/vt, v//vn or v/vt/vn (integers)", path
                )
            parts.append(match.group(1))
        corners = parts
    index = _numbers(corners, True, "face index", path, where)
    seen = np.repeat(np.asarray(f_seen, dtype=np.int64), arity)
    if (index == 0).any():
        k = int(np.argmax(index == 0))
        raise MeshDataError(f"{where(k)}: face index 0; OBJ indices start at 1 (or count back from -1)", path)
    resolved = np.where(index > 0, index - 1, seen + index)
    if (resolved < 0).any():
        k = int(np.argmax(resolved < 0))
        raise MeshDataError(
            f"{where(k)}: face indices out of range: relative index {int(index[k])} reaches before the first "
            f"vertex (only {int(seen[k])} vertices are defined above this line)",
            path,
        )
    if (resolved >= n).any():
        k = int(np.argmax(resolved >= n))
        raise MeshDataError(
            f"{where(k)}: face indices out of range: index {int(index[k])}, but the file defines {n} vertices", path
        )
    return vertices, _fan(arity, resolved)


# ----------------------------------------------------------------------------------------------
# OFF
# ----------------------------------------------------------------------------------------------

_OFF_HEADER = re.compile(rb"(ST)?(C)?(N)?(4)?(n)?OFF")
_OFF_COLOURS = (0, 3, 4)  # values after a face's indices: none, RGB or RGBA


def _read_off(path: Path, raw: bytes) -> tuple[np.ndarray, np.ndarray]:
    """OFF: header, counts, exactly the announced vertex and face lines, nothing after them."""
    raw = _text(raw, path, "OFF")
    if b"#" in raw:
        raw = _COMMENT.sub(b"", raw)
    lines = _tokenize(raw, path)
    if not len(lines):
        raise MeshDataError("file holds only comments", path)
    header_line, header = int(lines.number[0]), lines.row(0)
    match = _OFF_HEADER.fullmatch(header[0])
    if match is None:
        raise MeshDataError(
            f"line {header_line}: OFF file must start with 'OFF' (or COFF, NOFF, STOFF, ...), "
            f"found {_show(header[0])}",
            path,
        )
    st, colour, normals, four, ndim = match.groups()
    if four or ndim:
        raise MeshDataError(
            f"line {header_line}: {_show(header[0])} (homogeneous or n-dimensional OFF) is not supported", path
        )
    rest = header[1:]
    if rest and rest[0].upper() == b"BINARY":
        raise MeshDataError(f"line {header_line}: binary OFF is not supported", path)
    if rest:
        counts_line, counts, body = header_line, rest, 1
    elif len(lines) > 1:
        counts_line, counts, body = int(lines.number[1]), lines.row(1), 2
    else:
        counts_line, counts, body = header_line, [], 1
    if len(counts) not in (2, 3) or not all(_COUNT.fullmatch(t) for t in counts):
        raise MeshDataError(
            f"line {counts_line}: OFF header lacks the vertex and face counts ('n_vertices n_faces [n_edges]')", path
        )
    n_v, n_f = int(counts[0]), int(counts[1])
    data_lines = len(lines) - body
    if data_lines < n_v + n_f:
        last = int(lines.number[-1])
        raise MeshDataError(
            f"OFF header announces {n_v} vertices and {n_f} faces, but the file has only {data_lines} data lines "
            f"(ends at line {last})",
            path,
        )
    if data_lines > n_v + n_f:
        raise MeshDataError(
            f"line {int(lines.number[body + n_v + n_f])}: {data_lines - n_v - n_f} data lines after the {n_v} "
            f"vertices and {n_f} faces the header announces: the counts do not match the file",
            path,
        )
    tokens = lines.tokens

    vertex = slice(body, body + n_v)
    v_line, v_size, v_first = lines.number[vertex], lines.size[vertex], lines.first[vertex]
    base = 3 + (3 if normals else 0) + (2 if st else 0)
    allowed = (base + 3, base + 4) if colour else (base,)
    bad = ~np.isin(v_size, allowed) | (v_size != (v_size[0] if n_v else 0))
    if bad.any():
        i = int(np.argmax(bad))
        expected = " or ".join(str(a) for a in allowed)
        raise MeshDataError(
            f"line {v_line[i]}: vertex line has {int(v_size[i])} values; a {header[0].decode('latin-1')!r} "
            f"vertex has {expected}" + (", the same on every line" if colour else ""),
            path,
        )
    width = int(v_size[0]) if n_v else 3
    start = int(v_first[0]) if n_v else 0
    values = _numbers(
        tokens[start : start + n_v * width], False, "vertex coordinate", path, lambda k: f"line {v_line[k // width]}"
    )
    vertices = values.reshape(n_v, width)[:, :3]
    _check_coordinates(vertices, path, lambda i: f"line {v_line[i]}")

    face = slice(body + n_v, body + n_v + n_f)
    f_line, f_first = lines.number[face], lines.first[face]
    sizes = lines.size[face] - 1  # values after the corner count
    arity = _numbers(tokens[f_first], True, "face corner count", path, lambda f: f"line {f_line[f]}")
    extra = sizes - arity
    faults = [
        (arity < 3, lambda f: f"face has {int(arity[f])} corners; a face needs at least 3"),
        (extra < 0, lambda f: f"face announces {int(arity[f])} corners but lists only {int(sizes[f])} indices"),
        (
            ~np.isin(extra, _OFF_COLOURS),
            lambda f: f"face announces {int(arity[f])} corners but lists {int(sizes[f])} values after the count "
            f"({int(arity[f])} indices, then 0, 3 or 4 colour components were expected)",
        ),
        (
            extra != (extra[0] if n_f else 0),
            lambda f: f"face has {int(extra[f])} colour components, but the first face (line {f_line[0]}) "
            f"has {int(extra[0])}",
        ),
    ]
    first = min((int(np.argmax(mask)) for mask, _ in faults if mask.any()), default=None)
    if first is not None:
        message = next(describe(first) for mask, describe in faults if mask[first])
        raise MeshDataError(f"line {f_line[first]}: {message}", path)
    row = _row_of(arity)
    index = _numbers(
        tokens[_spans(f_first + 1, arity)], True, "face index", path, lambda k: f"line {f_line[row(k)]}"
    )
    if n_f and extra[0]:
        _numbers(
            tokens[_spans(f_first + 1 + arity, extra)], False, "face colour component", path,
            lambda k: f"line {f_line[k // int(extra[0])]}",
        )
    _check_polygons(arity, index, n_v, path, lambda f: f"line {f_line[f]}")
    return vertices, _fan(arity, index)


# ----------------------------------------------------------------------------------------------
# PLY
# ----------------------------------------------------------------------------------------------

_PLY_TYPES = {
    b"char": "i1", b"int8": "i1", b"uchar": "u1", b"uint8": "u1",
    b"short": "i2", b"int16": "i2", b"ushort": "u2", b"uint16": "u2",
    b"int": "i4", b"int32": "i4", b"uint": "u4", b"uint32": "u4",
    b"float": "f4", b"float32": "f4", b"double": "f8", b"float64": "f8",
}  # fmt: skip
_PLY_FORMATS = {b"ascii": None, b"binary_little_endian": "<", b"binary_big_endian": ">"}
_FACE_LISTS = ("vertex_indices", "vertex_index")


@dataclass
class _PlyProperty:
    name: str
    code: str  # numpy type code of the value (of the items, for a list)
    count_code: str | None = None  # numpy type code of a list's length; None for a scalar


@dataclass
class _PlyElement:
    name: str
    count: int
    line: int
    properties: list[_PlyProperty] = field(default_factory=list)


def _ply_header(path: Path, raw: bytes) -> tuple[str | None, list[_PlyElement], int, int]:
    """Parse the header: (endianness or None for ascii, elements, data offset, header lines)."""
    pos, line_no = 0, 0
    endian: str | None | bool = False  # False: no format line yet
    elements: list[_PlyElement] = []
    while True:
        newline = raw.find(b"\n", pos)
        end = len(raw) if newline < 0 else newline
        tokens = raw[pos:end].split()
        line_no += 1
        pos = end + 1
        if line_no == 1:
            if tokens != [b"ply"]:
                raise MeshDataError("line 1: not a PLY file (must start with a 'ply' line)", path)
        elif tokens[:1] == [b"end_header"]:
            if len(tokens) != 1:
                raise MeshDataError(f"line {line_no}: unexpected values after 'end_header'", path)
            break
        elif newline < 0:
            raise MeshDataError(f"file ends inside the PLY header (no 'end_header' line; line {line_no})", path)
        elif not tokens or tokens[0] in (b"comment", b"obj_info"):
            continue
        elif tokens[0] == b"format":
            if endian is not False or len(tokens) != 3 or tokens[1] not in _PLY_FORMATS or tokens[2] != b"1.0":
                raise MeshDataError(
                    f"line {line_no}: expected one 'format ascii|binary_little_endian|binary_big_endian 1.0' line", path
                )
            endian = _PLY_FORMATS[tokens[1]]
        elif tokens[0] == b"element":
            if len(tokens) != 3 or not _COUNT.fullmatch(tokens[2]):
                raise MeshDataError(f"line {line_no}: expected 'element NAME COUNT'", path)
            name = tokens[1].decode("latin-1")
            if any(e.name == name for e in elements):
                raise MeshDataError(f"line {line_no}: element '{name}' declared twice", path)
            elements.append(_PlyElement(name, int(tokens[2]), line_no))
        elif tokens[0] == b"property":
            if not elements:
                raise MeshDataError(f"line {line_no}: property before any element", path)
            if len(tokens) == 3 and tokens[1] in _PLY_TYPES:
                prop = _PlyProperty(tokens[2].decode("latin-1"), _PLY_TYPES[tokens[1]])
            elif (
                len(tokens) == 5 and tokens[1] == b"list" and tokens[3] in _PLY_TYPES
                and _PLY_TYPES.get(tokens[2], "f")[0] in "iu"
            ):
                prop = _PlyProperty(tokens[4].decode("latin-1"), _PLY_TYPES[tokens[3]], _PLY_TYPES[tokens[2]])
            else:
                raise MeshDataError(
                    f"line {line_no}: expected 'property TYPE NAME' or 'property list INT_TYPE TYPE NAME' "
                    f"(types: {', '.join(sorted(t.decode() for t in _PLY_TYPES))})",
                    path,
                )
            element = elements[-1]
            if any(p.name == prop.name for p in element.properties):
                raise MeshDataError(f"line {line_no}: property '{prop.name}' declared twice in '{element.name}'", path)
            element.properties.append(prop)
        else:
            raise MeshDataError(f"line {line_no}: unknown PLY header line {_show(tokens[0])}", path)
    if endian is False:
        raise MeshDataError("PLY header has no 'format' line", path)
    empty = next((e for e in elements if not e.properties), None)
    if empty is not None:
        raise MeshDataError(f"line {empty.line}: element '{empty.name}' declares no properties", path)
    return endian, elements, min(pos, len(raw)), line_no


def _ply_mesh_properties(path: Path, elements: list[_PlyElement]) -> tuple[_PlyElement, _PlyElement, str]:
    """The vertex and face elements and the name of the face index list, or a named error."""
    by_name = {e.name: e for e in elements}
    vertex, face = by_name.get("vertex"), by_name.get("face")
    if vertex is None:
        raise MeshDataError("PLY header declares no 'vertex' element", path)
    scalars = {p.name for p in vertex.properties if p.count_code is None}
    missing = [a for a in "xyz" if a not in scalars]
    if missing:
        raise MeshDataError(f"PLY 'vertex' element lacks the scalar properties {', '.join(missing)}", path)
    if face is None:
        raise MeshDataError("PLY header declares no 'face' element (a point cloud?): a mesh needs faces", path)
    lists = {p.name: p for p in face.properties if p.count_code is not None}
    name = next((n for n in _FACE_LISTS if n in lists), None)
    if name is None:
        raise MeshDataError("PLY 'face' element has no list property 'vertex_indices' (or 'vertex_index')", path)
    if lists[name].code[0] not in "iu":
        raise MeshDataError(f"PLY face list '{name}' must hold integers, not {lists[name].code}", path)
    return vertex, face, name


def _check_type(values: np.ndarray, code: str, what: str, path: Path, locate: Locate) -> np.ndarray:
    """Integers must fit the type the header declares for them (ascii values are free text)."""
    if code[0] in "iu" and len(values):
        info = np.iinfo(np.dtype(code))
        bad = (values < info.min) | (values > info.max)
        if bad.any():
            k = int(np.argmax(bad))
            raise MeshDataError(
                _at(locate(k), f"{what} {int(values[k])} does not fit its declared type {np.dtype(code).name}"), path
            )
    return values


def _ply_ascii(path: Path, raw: bytes, elements: list[_PlyElement], start: int, header_lines: int) -> tuple[dict, dict]:
    """ASCII body: one line per record, exactly the announced number of records per element.

    Returns the values per element and property (a list as ``(lengths, concatenated values)``)
    and the line number of each record per element.
    """
    body = raw[start:]
    nul = body.find(b"\x00")
    if nul >= 0:
        line = header_lines + body.count(b"\n", 0, nul) + 1
        raise MeshDataError(f"line {line}: NUL byte in the data of an ascii PLY (binary content)", path)
    lines = _tokenize(body, path, header_lines + 1)
    announced = sum(e.count for e in elements)
    if len(lines) != announced:
        counts = " + ".join(f"{e.count} {e.name}" for e in elements)
        detail = (
            f"the file ends after {len(lines)} (last data line {int(lines.number[-1]) if len(lines) else header_lines})"
            if len(lines) < announced
            else f"line {int(lines.number[announced])} is the first of {len(lines) - announced} more"
        )
        raise MeshDataError(f"the header announces {counts} = {announced} data lines, but {detail}", path)
    values: dict[str, dict] = {}
    numbers: dict[str, np.ndarray] = {}
    cursor = 0
    for element in elements:
        values[element.name] = _ply_ascii_element(path, element, lines, cursor)
        numbers[element.name] = lines.number[cursor : cursor + element.count]
        cursor += element.count
    return values, numbers


def _ply_ascii_element(path: Path, element: _PlyElement, lines: _Lines, lo: int) -> dict:
    """The values of one element's lines, each line holding exactly what the properties declare."""
    props = element.properties
    lists = [p for p in props if p.count_code is not None]
    count, n_props = element.count, len(props)
    number, size = lines.number[lo : lo + count], lines.size[lo : lo + count]
    where = lambda r: f"line {number[r]}"  # noqa: E731
    columns: dict[str, np.ndarray] = {}
    lengths: dict[str, np.ndarray] = {}
    if not lists:
        if (size != n_props).any():
            r = int(np.argmax(size != n_props))
            names = " ".join(p.name for p in props)
            raise MeshDataError(
                f"{where(r)}: '{element.name}' line has {int(size[r])} values, but the header declares "
                f"{n_props} properties ({names})",
                path,
            )
        start = int(lines.first[lo]) if count else 0
        block = lines.tokens[start : start + count * n_props].reshape(count, n_props)
        for j, p in enumerate(props):
            columns[p.name] = block[:, j]
    elif len(lists) > 1 or not _ply_ascii_single_list(lines, lo, count, props, columns, lengths):
        _ply_ascii_walk(path, element, lines, lo, columns, lengths)
    out: dict = {}
    for p in props:
        if p.count_code is None:
            locate = where
        else:
            row = _row_of(lengths[p.name])
            locate = lambda k, row=row: where(row(k))  # noqa: E731
        parsed = _numbers(columns[p.name], p.code[0] in "iu", f"'{p.name}' value", path, locate)
        parsed = _check_type(parsed, p.code, f"'{p.name}' value", path, locate)
        if p.count_code is None:
            out[p.name] = parsed
        else:
            _check_type(lengths[p.name], p.count_code, f"'{p.name}' list length", path, where)
            out[p.name] = (lengths[p.name], parsed)
    return out


def _ply_ascii_single_list(lines: _Lines, lo: int, count: int, props, columns, lengths) -> bool:
    """Fast path for elements with one list (the usual face): all lines at once, with numpy.

    Returns False (and leaves the error to :func:`_ply_ascii_walk`) when any line does not
    hold exactly its list's announced length of values.
    """
    (j,) = [i for i, p in enumerate(props) if p.count_code is not None]
    before, after = j, len(props) - j - 1
    size, first, tokens = lines.size[lo : lo + count], lines.first[lo : lo + count], lines.tokens
    if (size < before + 1 + after).any():
        return False
    heads = tokens[first + before]
    if heads.dtype.itemsize > 18 or heads.tobytes().translate(None, b"0123456789+\0"):
        return False
    try:
        counts = heads.astype(np.int64)
    except ValueError:
        return False
    if (size != before + 1 + counts + after).any():
        return False
    for i in range(before):
        columns[props[i].name] = tokens[first + i]
    for i in range(after):
        columns[props[j + 1 + i].name] = tokens[first + size - after + i]
    columns[props[j].name] = tokens[_spans(first + before + 1, counts)]
    lengths[props[j].name] = counts
    return True


def _ply_ascii_walk(path: Path, element: _PlyElement, lines: _Lines, lo: int, columns, lengths) -> None:
    """General ascii record walk, line by line (several lists per line, or a line that does not fit)."""
    values: dict[str, list[bytes]] = {p.name: [] for p in element.properties}
    counts: dict[str, list[int]] = {p.name: [] for p in element.properties if p.count_code is not None}
    for r in range(element.count):
        line_no, line_tokens = int(lines.number[lo + r]), lines.row(lo + r)
        pos, size = 0, len(line_tokens)
        for p in element.properties:
            if pos >= size:
                raise MeshDataError(f"line {line_no}: '{element.name}' line ends before its property '{p.name}'", path)
            if p.count_code is None:
                values[p.name].append(line_tokens[pos])
                pos += 1
                continue
            head = line_tokens[pos]
            if not _COUNT.fullmatch(head):
                raise MeshDataError(
                    f"line {line_no}: length {_show(head)} of list '{p.name}' is not a non-negative integer", path
                )
            k = int(head)
            if pos + 1 + k > size:
                noun = "corners" if p.name in _FACE_LISTS else "values"
                raise MeshDataError(
                    f"line {line_no}: list '{p.name}' announces {k} {noun}, but the line has only "
                    f"{size - pos - 1} values after the length",
                    path,
                )
            values[p.name].extend(line_tokens[pos + 1 : pos + 1 + k])
            counts[p.name].append(k)
            pos += 1 + k
        if pos != size:
            raise MeshDataError(
                f"line {line_no}: {size - pos} values after the last property of '{element.name}' "
                "(list lengths and values do not match)",
                path,
            )
    for name, tokens in values.items():
        columns[name] = _token_array(tokens)
    for name, ks in counts.items():
        lengths[name] = np.asarray(ks, dtype=np.int64)


def _ply_binary(path: Path, raw: bytes, elements: list[_PlyElement], start: int, endian: str) -> dict:
    """Binary body: records of fixed layout read as numpy views; the data must end exactly."""
    offset = start
    values: dict[str, dict] = {}
    for element in elements:
        if all(p.count_code is None for p in element.properties):
            dtype = np.dtype([(p.name, endian + p.code) for p in element.properties])
            need = element.count * dtype.itemsize
            if len(raw) - offset < need:
                raise MeshDataError(
                    f"file ends inside element '{element.name}': the header announces {element.count} records of "
                    f"{dtype.itemsize} bytes ({need} bytes), {len(raw) - offset} bytes are left",
                    path,
                )
            records = np.frombuffer(raw, dtype=dtype, count=element.count, offset=offset)
            values[element.name] = {p.name: records[p.name] for p in element.properties}
            offset += need
        else:
            values[element.name], offset = _ply_binary_lists(path, raw, offset, element, endian)
    if offset != len(raw):
        counts = ", ".join(f"{e.count} {e.name}" for e in elements)
        raise MeshDataError(
            f"{len(raw) - offset} bytes after the last element the header announces ({counts}): the header's "
            "counts do not describe the file",
            path,
        )
    return values


def _ply_binary_lists(path: Path, raw: bytes, offset: int, element: _PlyElement, endian: str) -> tuple[dict, int]:
    """Read binary records with list properties in runs of equal layout.

    A record's length depends on its list lengths, so records cannot be located without reading
    the ones before. The record at the current offset fixes a layout (its list lengths); the
    following records are viewed with that layout in growing windows as long as their lengths
    agree, and each run is one numpy view. All-triangle files (and MeshLab's per-face texture
    coordinates, 3 + 6 values) are one run; after a run shorter than 16 records the rest is
    read by :func:`_ply_binary_walk` (layouts that change every few records).
    """
    props = element.properties
    lists = [p for p in props if p.count_code is not None]
    parts: dict[str, list] = {p.name: [] for p in props}
    lengths: dict[str, list] = {p.name: [] for p in lists}
    remaining, record, window = element.count, 0, 64
    size = len(raw)
    while remaining:
        pos, layout = offset, []
        for p in props:
            if p.count_code is not None:
                count_size = np.dtype(p.count_code).itemsize
                if pos + count_size > size:
                    break
                k = int(np.frombuffer(raw, dtype=endian + p.count_code, count=1, offset=pos)[0])
                if k < 0:
                    raise MeshDataError(f"{element.name} {record}: list '{p.name}' has negative length {k}", path)
                layout.append(k)
                pos += count_size + k * np.dtype(p.code).itemsize
            else:
                pos += np.dtype(p.code).itemsize
        if len(layout) < len(lists) or pos > size:
            raise MeshDataError(
                f"file ends inside {element.name} {record} (the header announces {element.count} records)", path
            )
        fields, shape = [], iter(layout)
        for p in props:
            if p.count_code is None:
                fields.append((p.name, endian + p.code))
            else:
                fields += [(p.name + "\0length", endian + p.count_code), (p.name, endian + p.code, (next(shape),))]
        dtype = np.dtype(fields)
        limit = min(remaining, (size - offset) // dtype.itemsize)
        take = 0
        while take < limit:
            width = min(window, limit - take)
            block = np.frombuffer(raw, dtype=dtype, count=width, offset=offset + take * dtype.itemsize)
            same = np.ones(width, dtype=bool)
            for p, k in zip(lists, layout):
                same &= block[p.name + "\0length"] == k
            if same.all():
                take += width
                window = min(4 * window, 1 << 20)
            else:
                take += int(np.argmin(same))
                break
        window = int(np.clip(2 * take, 16, 1 << 20))
        run = np.frombuffer(raw, dtype=dtype, count=take, offset=offset)
        for p in props:
            parts[p.name].append(run[p.name].reshape(-1))
        for p, k in zip(lists, layout):
            lengths[p.name].append(np.full(take, k, dtype=np.int64))
        offset += take * dtype.itemsize
        remaining -= take
        record += take
        if remaining and take < 16:  # layouts change every few records: walk the rest
            rest, offset = _ply_binary_walk(path, raw, offset, element, endian, record)
            for p in props:
                if p.count_code is None:
                    parts[p.name].append(rest[p.name])
                else:
                    lengths[p.name].append(rest[p.name][0])
                    parts[p.name].append(rest[p.name][1])
            break
    out: dict = {}
    for p in props:
        flat = np.concatenate(parts[p.name]) if parts[p.name] else np.zeros(0, dtype=p.code)
        if p.count_code is None:
            out[p.name] = flat
        else:
            out[p.name] = (np.concatenate(lengths[p.name]) if lengths[p.name] else np.zeros(0, np.int64), flat)
    return out, offset


def _ply_binary_walk(path: Path, raw: bytes, offset: int, element: _PlyElement, endian: str, record: int):
    """Locate the remaining binary records one by one, then gather every property with numpy.

    For records whose list lengths change every few records (triangles mixed with quads),
    where runs of equal layout are short: the Python loop reads only the list lengths (a few
    bytes per record); the values are gathered afterwards in one numpy pass per property.
    Returns ``{name: values or (lengths, values)}`` for records ``record ..`` and the end offset.
    """
    props, size = element.properties, len(raw)
    order = "little" if endian == "<" else "big"
    layout = [
        (np.dtype(p.count_code).itemsize if p.count_code else 0, bool(p.count_code and p.count_code[0] == "i"),
         np.dtype(p.code).itemsize)
        for p in props
    ]  # fmt: skip
    starts: list[int] = []
    counts: list[list[int]] = [[] for p in props if p.count_code is not None]
    pos = offset
    for r in range(record, element.count):
        starts.append(pos)
        li = 0
        for count_size, signed, item_size in layout:
            if not count_size:
                pos += item_size
                continue
            if pos + count_size > size:
                raise MeshDataError(f"file ends inside {element.name} {r} (the header announces {element.count})", path)
            if count_size == 1 and not signed:
                k = raw[pos]
            else:
                k = int.from_bytes(raw[pos : pos + count_size], order, signed=signed)
            if k < 0:
                raise MeshDataError(f"{element.name} {r}: a list has negative length {k}", path)
            counts[li].append(k)
            li += 1
            pos += count_size + k * item_size
        if pos > size:
            raise MeshDataError(f"file ends inside {element.name} {r} (the header announces {element.count})", path)
    data = np.frombuffer(raw, dtype=np.uint8)
    cursor = np.asarray(starts, dtype=np.int64)
    out: dict = {}
    li = 0
    for p, (count_size, _, item_size) in zip(props, layout):
        if not count_size:
            out[p.name] = data[_spans(cursor, np.full(len(cursor), item_size))].view(endian + p.code)
            cursor = cursor + item_size
        else:
            k = np.asarray(counts[li], dtype=np.int64)
            li += 1
            out[p.name] = (k, data[_spans(cursor + count_size, k * item_size)].view(endian + p.code))
            cursor = cursor + count_size + k * item_size
    return out, pos


def _read_ply(path: Path, raw: bytes) -> tuple[np.ndarray, np.ndarray]:
    """PLY: header, then every element (ascii or binary) exactly as declared."""
    endian, elements, start, header_lines = _ply_header(path, raw)
    vertex, face, list_name = _ply_mesh_properties(path, elements)
    if endian is None:
        values, lines = _ply_ascii(path, raw, elements, start, header_lines)
        vertex_at = lambda i: f"line {lines['vertex'][i]}"  # noqa: E731
        face_at = lambda f: f"line {lines['face'][f]}"  # noqa: E731
    else:
        values = _ply_binary(path, raw, elements, start, endian)
        vertex_at = face_at = lambda i: None  # noqa: E731  (the messages name the element number)
    columns = values["vertex"]
    vertices = np.stack([np.asarray(columns[a], dtype=np.float64) for a in "xyz"], axis=1)
    _check_coordinates(vertices, path, vertex_at)
    arity, flat = values["face"][list_name]
    flat = np.asarray(flat).astype(np.int64)
    _check_polygons(arity, flat, len(vertices), path, face_at)
    return vertices, _fan(arity, flat)


# ----------------------------------------------------------------------------------------------
# STL
# ----------------------------------------------------------------------------------------------

_STL_FACET = np.dtype([("normal", "<f4", (3,)), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])
_STL_KEYWORDS = {0: b"facet", 1: b"normal", 5: b"outer", 6: b"loop", 7: b"vertex", 11: b"vertex", 15: b"vertex",
                 19: b"endloop", 20: b"endfacet"}  # fmt: skip
_STL_CORNERS = [8, 9, 10, 12, 13, 14, 16, 17, 18]  # token columns of a facet's 9 corner coordinates


def _stl_binary_blocks(raw: bytes) -> list[tuple[int, int]] | None:
    """``(offset, facet count)`` of the binary STLs the file consists of, or None if it is not binary.

    A binary STL is an 80-byte header, a facet count and 50 bytes per facet; the file must end
    exactly there, or exactly where a further such STL appended to it ends.
    """
    blocks, offset = [], 0
    while offset < len(raw):
        if len(raw) - offset < 84:
            return None
        count = int.from_bytes(raw[offset + 80 : offset + 84], "little")
        if offset + 84 + 50 * count > len(raw):
            return None
        blocks.append((offset, count))
        offset += 84 + 50 * count
    return blocks or None


_HASH = np.array([0x9E3779B97F4A7C15, 0xC2B2AE3D27D4EB4F, 0x165667B19E3779F9], dtype=np.uint64)


def _merge_coincident(corners: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge exactly coincident facet corners ``(m, 3, 3)``, numbering them by first appearance.

    Corners are grouped by one stable sort of a hash of their bit patterns (a quarter of the
    time of sorting the coordinates, ten times faster than ``np.unique(axis=0)``); the groups
    are then checked to hold equal points, and sorted by the coordinates themselves should a
    hash ever collide. ``-0.0`` and ``0.0`` are the same point.
    """
    points = np.ascontiguousarray(corners.reshape(-1, 3) + 0.0)  # -0.0 + 0.0 is 0.0
    bits = points.view(np.uint64)
    key = (bits[:, 0] * _HASH[0]) ^ (bits[:, 1] * _HASH[1]) ^ (bits[:, 2] * _HASH[2])
    order = np.argsort(key, kind="stable")
    new = np.ones(len(points), dtype=bool)
    new[1:] = key[order][1:] != key[order][:-1]
    ordered = points[order]
    group = np.cumsum(new) - 1  # group of each sorted corner
    if not (ordered == ordered[np.flatnonzero(new)][group]).all():  # a collision: sort the coordinates
        order = np.lexsort((points[:, 2], points[:, 1], points[:, 0]))  # stable as well
        ordered = points[order]
        new[1:] = (ordered[1:] != ordered[:-1]).any(axis=1)
        group = np.cumsum(new) - 1
    first = order[np.flatnonzero(new)]  # stable sorts: each group's first appearance in the file
    rank = np.empty(len(first), dtype=np.int64)
    rank[np.argsort(first)] = np.arange(len(first))
    inverse = np.empty(len(points), dtype=np.int64)
    inverse[order] = rank[group]
    return points[np.sort(first)], inverse.reshape(-1, 3)


def _read_stl(path: Path, raw: bytes) -> tuple[np.ndarray, np.ndarray]:
    """STL: binary (one or several concatenated) when the size fits the counts, else ASCII."""
    blocks = _stl_binary_blocks(raw)
    if blocks is not None:
        parts = []
        for number, (offset, count) in enumerate(blocks):
            facets = np.frombuffer(raw, dtype=_STL_FACET, count=count, offset=offset + 84)
            corners = facets["corners"].astype(np.float64)
            first = sum(c for _, c in blocks[:number])
            bad = ~(np.abs(corners.reshape(-1, 9)) <= FLOAT32_MAX).all(axis=1)
            if bad.any():
                raise MeshDataError(f"facet {first + int(np.argmax(bad))} has NaN or infinite coordinates", path)
            parts.append(corners)
        return _stl_parts(parts)
    if raw.lstrip()[:5].lower() == b"solid" and b"\x00" not in raw:
        return _stl_parts(_stl_ascii(path, raw))
    count = int.from_bytes(raw[80:84], "little") if len(raw) >= 84 else None
    detail = (
        f"too short for a binary STL ({len(raw)} bytes, at least 84 needed)"
        if count is None
        else f"as binary STL its header announces {count} facets = {84 + 50 * count} bytes, but the file has {len(raw)}"
    )
    raise MeshDataError(f"not an ASCII STL (no 'solid' at the start, or binary content), and {detail}", path)


def _stl_parts(parts: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """One multi-part mesh from the corners of each solid, merged within each solid."""
    vertices, faces, base = [], [], 0
    for corners in parts:
        if len(corners):
            v, f = _merge_coincident(corners)
            vertices.append(v)
            faces.append(f + base)
            base += len(v)
    if not vertices:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    return np.concatenate(vertices), np.concatenate(faces)


def _stl_ascii(path: Path, raw: bytes) -> list[np.ndarray]:
    """ASCII STL: ``solid`` blocks of facets (21 tokens each), every block closed by ``endsolid``."""
    lines = _tokenize(_text(raw, path, "STL"), path)
    heads = np.char.lower(lines.tokens[lines.first])
    markers = np.flatnonzero((heads == b"solid") | (heads == b"endsolid"))
    opening = heads[markers] == b"solid"
    wrong = opening != (np.arange(len(markers)) % 2 == 0)  # solid, endsolid, solid, endsolid, ...
    if wrong.any():
        i = int(np.argmax(wrong))
        at = int(lines.number[markers[i]])
        if opening[i]:
            opened = int(lines.number[markers[i - 1]])
            raise MeshDataError(f"line {at}: 'solid' inside the solid opened at line {opened} (no 'endsolid')", path)
        raise MeshDataError(f"line {at}: 'endsolid' without 'solid'", path)
    if len(markers) % 2:
        opened = int(lines.number[markers[-1]])
        raise MeshDataError(f"file ends inside the solid opened at line {opened} (no 'endsolid': truncated?)", path)
    inside = np.zeros(len(lines) + 1, dtype=np.int64)  # +1 from a 'solid' line on, -1 after its 'endsolid'
    np.add.at(inside, markers[0::2], 1)
    np.add.at(inside, markers[1::2] + 1, -1)
    outside = np.cumsum(inside)[:-1] == 0
    if outside.any():
        raise MeshDataError(
            f"line {int(lines.number[np.argmax(outside)])}: data outside a 'solid ... endsolid' block", path
        )
    line_of = lambda k: int(lines.number[np.searchsorted(lines.first, k, side="right") - 1])  # noqa: E731
    parts = []
    for opened, closed in zip(markers[0::2], markers[1::2]):
        lo, hi = int(lines.first[opened] + lines.size[opened]), int(lines.first[closed])
        parts.append(_stl_ascii_solid(path, lines.tokens[lo:hi], lambda k, lo=lo: line_of(lo + k)))
    return parts


def _stl_ascii_solid(path: Path, tokens: np.ndarray, line_of: Callable[[int], int]) -> np.ndarray:
    """The corners ``(m, 3, 3)`` of one solid's facets, every keyword and number checked."""
    m = len(tokens) // 21
    table = tokens[: 21 * m].reshape(m, 21)
    for column, keyword in _STL_KEYWORDS.items():
        bad = np.char.lower(table[:, column]) != keyword
        if bad.any():
            f = int(np.argmax(bad))
            raise MeshDataError(
                f"line {line_of(21 * f + column)}: expected {keyword.decode()!r} in facet {f}, "
                f"found {_show(table[f, column])}",
                path,
            )
    if len(tokens) != 21 * m:
        raise MeshDataError(
            f"line {line_of(21 * m)}: incomplete facet before 'endsolid' ({_show(tokens[21 * m])} ...)", path
        )
    columns = np.array([2, 3, 4] + _STL_CORNERS)  # the normal (checked, not used), then the corners
    values = _numbers(
        table[:, columns].reshape(-1), False, "facet value", path,
        lambda k: f"line {line_of(21 * (k // 12) + int(columns[k % 12]))}",
    )
    corners = values.reshape(m, 12)[:, 3:].reshape(m, 3, 3)
    bad = ~(np.abs(corners.reshape(-1)) <= FLOAT32_MAX)
    if bad.any():
        k = int(np.argmax(bad))
        f = k // 9
        raise MeshDataError(
            f"line {line_of(21 * f + _STL_CORNERS[k % 9])}: facet {f} has NaN, infinite or beyond-float32 "
            f"coordinates: {corners[f].tolist()}",
            path,
        )
    return corners


# ----------------------------------------------------------------------------------------------
# Public entry points
# ----------------------------------------------------------------------------------------------

_READERS = {".obj": _read_obj, ".off": _read_off, ".ply": _read_ply, ".stl": _read_stl}


def read_mesh(path: str | Path, name: str | None = None) -> Mesh:
    """Read one triangle mesh (OBJ, PLY, OFF or STL), vertices in file order, polygons fanned.

    Raises:
        MeshDataError: naming the file and the fault (missing, empty, unknown format, a count,
            record, corner count or value that disagrees with the file's own structure, NaN,
            infinite or beyond-float32 coordinates, face index out of range, no faces), with the
            line number in a text file.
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
    vertices, faces = _READERS[suffix](path, raw)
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
