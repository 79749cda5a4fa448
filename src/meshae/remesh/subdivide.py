"""Iterative 1-to-4 midpoint subdivision that records the semi-regular hierarchy (§6.2, eq. 2.2).

A semi-regular (SR) mesh of refinement level ``rl`` is obtained from a coarse base mesh by
splitting every face into four ``rl`` times (§2.1.1, Fig. 6.3); it has
``4**rl * n_base_faces`` faces (eq. 2.2). Each base face becomes a *patch*: a regular
triangular grid of ``N = 2**rl`` intervals per side with ``P = (N + 1)(N + 2) / 2`` vertices.

The patch table is the central data structure. Grid point ``(i, j)`` of base face
``p = (c0, c1, c2)`` lies at barycentric coordinates ``(1 - (i + j)/N, i/N, j/N)`` with respect
to ``(c0, c1, c2)``; corners are ``(0, 0) = c0``, ``(N, 0) = c1``, ``(0, N) = c2``. Points are stored
row-major, ``i = 0..N``, ``j = 0..N - i``, so the local index of ``(i, j)`` is
``i (N + 1) - i (i - 1) / 2 + j`` (:func:`grid_index`).

One refinement step doubles ``N``: grid point ``(i', j')`` of the new grid is the old point
``(i'/2, j'/2)`` when both are even, and otherwise the midpoint of an old grid edge. The new
vertices are created once per *unique* old edge (``np.unique`` over sorted vertex pairs), so a
vertex on an edge shared by two base faces belongs to both patches, and the vertex numbering is
deterministic: base vertices first, then the vertices of level 1, 2, ... in the lexicographic
order of the edge they split. Hence refining a level-``l`` mesh once gives exactly
``subdivide(base, l + 1)`` when the positions were not changed.

Faces are ordered patch-major: face ``p * N**2 + t`` is triangle ``t`` of the local grid
template (:func:`grid_faces`) of patch ``p``, oriented like the base face. The trimesh and
libigl subdivision routines return neither the patch table nor a deterministic hierarchy, which
is why this is written here.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from meshae.geometry.mesh import validate_arrays

__all__ = [
    "SemiRegularMesh",
    "subdivide",
    "check_semiregular",
    "grid_index",
    "grid_points",
    "grid_faces",
    "patch_side_indices",
]


def grid_index(i: np.ndarray | int, j: np.ndarray | int, n: int) -> np.ndarray | int:
    """Row-major local index of grid point ``(i, j)`` in a triangle grid with ``n`` intervals."""
    return i * (n + 1) - (i * (i - 1)) // 2 + j


def grid_points(n: int) -> np.ndarray:
    """``(P, 2)`` integer grid coordinates ``(i, j)`` in row-major order (``i``, then ``j <= n - i``)."""
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    keep = (i + j) <= n
    return np.stack([i[keep], j[keep]], axis=1)


def grid_faces(n: int) -> np.ndarray:
    """``(n*n, 3)`` triangles of the patch grid in local indices, oriented like ``(c0, c1, c2)``.

    The "up" triangles ``(i, j), (i+1, j), (i, j+1)`` come first (row-major over ``(i, j)``),
    then the "down" triangles ``(i+1, j), (i+1, j+1), (i, j+1)``.
    """
    ij = grid_points(n)
    i, j = ij[:, 0], ij[:, 1]
    up = (i + j) <= n - 1
    iu, ju = i[up], j[up]
    up_faces = np.stack(
        [grid_index(iu, ju, n), grid_index(iu + 1, ju, n), grid_index(iu, ju + 1, n)], axis=1
    )
    down = (i + j) <= n - 2
    idn, jdn = i[down], j[down]
    down_faces = np.stack(
        [grid_index(idn + 1, jdn, n), grid_index(idn + 1, jdn + 1, n), grid_index(idn, jdn + 1, n)],
        axis=1,
    )
    return np.concatenate([up_faces, down_faces]).astype(np.int64)


def patch_side_indices(n: int) -> np.ndarray:
    """``(3, n + 1)`` local indices along the three patch sides, walking ``c0→c1``, ``c1→c2``, ``c2→c0``."""
    k = np.arange(n + 1)
    return np.stack(
        [grid_index(k, 0, n), grid_index(n - k, k, n), grid_index(0, n - k, n)]
    ).astype(np.int64)


def _refinement_sources(n: int) -> tuple[np.ndarray, np.ndarray]:
    """For the grid with ``2n`` intervals: the two old local indices each new point is the midpoint of.

    Points with both coordinates even copy the old point (both sources equal). Odd ``i``, even
    ``j``: edge along ``i``; even ``i``, odd ``j``: edge along ``j``; both odd: the diagonal edge
    ``((i-1)/2, (j+1)/2)``–``((i+1)/2, (j-1)/2)``.
    """
    ij = grid_points(2 * n)
    i, j = ij[:, 0], ij[:, 1]
    di = np.where(i % 2 == 1, 1, 0)
    dj = np.where(j % 2 == 1, 1, 0)
    diagonal = (di == 1) & (dj == 1)
    dj = np.where(diagonal, -1, dj)
    ia, ja = (i - di) // 2, (j - dj) // 2
    ib, jb = (i + di) // 2, (j + dj) // 2
    return grid_index(ia, ja, n).astype(np.int64), grid_index(ib, jb, n).astype(np.int64)


@dataclass(frozen=True, eq=False)
class SemiRegularMesh:
    """A semi-regular mesh with its subdivision hierarchy (§2.1.1, §6.2).

    Attributes:
        base_vertices: ``(b, 3)`` coarse base mesh positions.
        base_faces: ``(nb, 3)`` base faces.
        level: refinement level ``rl``.
        vertices: ``(n, 3)`` current positions (midpoint or fitted); the first ``b`` are the base
            vertices.
        faces: ``(nb * 4**level, 3)`` faces, patch-major, oriented like their base face.
        face_base: ``(F,)`` base-face (patch) id of each face.
        patch_vertices: ``(nb, P)`` vertex index of each grid point ``(i, j)`` of each patch
            (see the module docstring for the ordering), ``P = (N + 1)(N + 2) / 2``, ``N = 2**level``.
        vertex_level: ``(n,)`` level at which each vertex was created (0 = base vertex).
    """

    base_vertices: np.ndarray
    base_faces: np.ndarray
    level: int
    vertices: np.ndarray
    faces: np.ndarray
    face_base: np.ndarray
    patch_vertices: np.ndarray
    vertex_level: np.ndarray

    @property
    def n_vertices(self) -> int:
        return int(self.vertices.shape[0])

    @property
    def n_faces(self) -> int:
        return int(self.faces.shape[0])

    @property
    def n_base_faces(self) -> int:
        return int(self.base_faces.shape[0])

    @property
    def grid_size(self) -> int:
        """``N = 2**level``, the number of grid intervals along each patch side."""
        return 2**self.level

    @property
    def patch_size(self) -> int:
        """``P = (N + 1)(N + 2) / 2`` vertices per patch (153 for level 4)."""
        n = self.grid_size
        return (n + 1) * (n + 2) // 2

    def patch_faces(self) -> np.ndarray:
        """``(nb, N*N, 3)`` faces of every patch in patch-local grid indices.

        ``patch_vertices[p][patch_faces()[p]]`` gives the faces of patch ``p`` in the order they
        appear in :attr:`faces`. The template is the same for every patch because each patch grid
        is laid out in its base face's vertex order.
        """
        template = grid_faces(self.grid_size)
        return np.broadcast_to(template, (self.n_base_faces,) + template.shape).copy()

    def with_vertices(self, vertices: np.ndarray) -> "SemiRegularMesh":
        """The same hierarchy with new positions (e.g. after fitting, eq. 6.4)."""
        vertices = np.asarray(vertices, dtype=np.float64)
        if vertices.shape != self.vertices.shape:
            raise ValueError(
                f"with_vertices: expected positions of shape {self.vertices.shape}, got {vertices.shape}"
            )
        if not np.isfinite(vertices).all():
            raise ValueError("with_vertices: positions contain NaN or infinite values")
        return replace(self, vertices=vertices.copy())

    def refine(self) -> "SemiRegularMesh":
        """One more 1-to-4 midpoint step from the *current* vertex positions (§6.2)."""
        n = self.grid_size
        source_a, source_b = _refinement_sources(n)
        vertex_a = self.patch_vertices[:, source_a]
        vertex_b = self.patch_vertices[:, source_b]
        is_new = vertex_a != vertex_b
        pairs = np.sort(np.stack([vertex_a[is_new], vertex_b[is_new]], axis=1), axis=1)
        edges, new_id = np.unique(pairs, axis=0, return_inverse=True)
        new_id = new_id.reshape(-1)
        patch_vertices = vertex_a.copy()
        patch_vertices[is_new] = self.n_vertices + new_id
        midpoints = 0.5 * (self.vertices[edges[:, 0]] + self.vertices[edges[:, 1]])
        vertices = np.concatenate([self.vertices, midpoints])
        vertex_level = np.concatenate(
            [self.vertex_level, np.full(len(edges), self.level + 1, dtype=np.int64)]
        )
        return _assemble(
            self.base_vertices, self.base_faces, self.level + 1, vertices, patch_vertices, vertex_level
        )


def _assemble(base_vertices, base_faces, level, vertices, patch_vertices, vertex_level) -> SemiRegularMesh:
    template = grid_faces(2**level)
    faces = patch_vertices[:, template].reshape(-1, 3)
    face_base = np.repeat(np.arange(len(base_faces), dtype=np.int64), len(template))
    return SemiRegularMesh(
        base_vertices=base_vertices,
        base_faces=base_faces,
        level=level,
        vertices=vertices,
        faces=faces,
        face_base=face_base,
        patch_vertices=patch_vertices,
        vertex_level=vertex_level,
    )


def subdivide(base_vertices: np.ndarray, base_faces: np.ndarray, level: int) -> SemiRegularMesh:
    """Refine a base mesh ``level`` times by 1-to-4 midpoint subdivision (§6.2, Fig. 6.3, eq. 2.2).

    Raises:
        MeshDataError: malformed arrays (shape, NaN, index range).
        ValueError: negative level, or base faces that repeat a vertex (degenerate patches).
    """
    base_vertices, base_faces = validate_arrays(base_vertices, base_faces, source="base mesh")
    if base_vertices.ndim != 2:
        raise ValueError(f"subdivide: base vertices must have shape (b, 3), got {base_vertices.shape}")
    if int(level) != level or level < 0:
        raise ValueError(f"subdivide: refinement level must be a non-negative integer, got {level!r}")
    level = int(level)
    repeated = (
        (base_faces[:, 0] == base_faces[:, 1])
        | (base_faces[:, 1] == base_faces[:, 2])
        | (base_faces[:, 0] == base_faces[:, 2])
    )
    if repeated.any():
        first = int(np.argmax(repeated))
        raise ValueError(
            f"subdivide: {int(repeated.sum())} base faces repeat a vertex (first: face {first} = "
            f"{base_faces[first].tolist()}); such a patch has no regular grid"
        )
    base_vertices = base_vertices.copy()
    base_faces = base_faces.copy()
    sr = _assemble(
        base_vertices,
        base_faces,
        0,
        base_vertices.copy(),
        base_faces[:, [0, 2, 1]].copy(),  # level-0 grid order: (0,0)=c0, (0,1)=c2, (1,0)=c1
        np.zeros(len(base_vertices), dtype=np.int64),
    )
    for _ in range(level):
        sr = sr.refine()
    return sr


def _canonical_rotation(faces: np.ndarray) -> np.ndarray:
    """Rotate each triangle so that its smallest index comes first (keeps orientation)."""
    shift = np.argmin(faces, axis=1)
    cols = (shift[:, None] + np.arange(3)[None, :]) % 3
    return np.take_along_axis(faces, cols, axis=1)


def _edge_face_counts(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unique undirected edges ``(e, 2)`` and the number of faces each belongs to."""
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    unique, counts = np.unique(edges, axis=0, return_counts=True)
    return unique, counts


def check_semiregular(sr: SemiRegularMesh) -> list[str]:
    """List the semi-regular properties (§2.1.1, eq. 2.2) that ``sr`` violates; empty means OK.

    Checked: face count ``4**rl * nb``; patch table shape, index range, distinct vertices per
    patch, corners equal to the base faces; every vertex of the mesh in some patch; the faces of
    each patch (``face_base``) equal its grid template :meth:`SemiRegularMesh.patch_faces`;
    neighbouring patches share the same vertices along their common base edge (in reverse
    order for consistently oriented neighbours); every vertex that is not a base vertex has
    valence 6 unless it lies on an edge that does not have exactly two faces (boundary or
    non-manifold edge, which the thesis's base meshes may contain).
    """
    problems: list[str] = []
    nb = len(sr.base_faces)
    n_grid = sr.grid_size
    expected_faces = nb * 4**sr.level
    n = len(sr.vertices)
    if sr.faces.ndim != 2 or sr.faces.shape[1:] != (3,):
        return [f"faces must have shape (F, 3), got {sr.faces.shape}"]
    if len(sr.faces) != expected_faces:
        problems.append(
            f"face count {len(sr.faces)} != 4^{sr.level} x {nb} base faces = {expected_faces} (eq. 2.2)"
        )
    if len(sr.faces) and (sr.faces.min() < 0 or sr.faces.max() >= n):
        problems.append(f"face indices out of range 0..{n - 1}")
        return problems
    if len(sr.vertex_level) != n:
        problems.append(f"vertex_level has {len(sr.vertex_level)} entries for {n} vertices")
    table = sr.patch_vertices
    if table.shape != (nb, sr.patch_size):
        problems.append(f"patch table shape {table.shape} != (nb, P) = {(nb, sr.patch_size)}")
        return problems
    if table.size and (table.min() < 0 or table.max() >= n):
        problems.append(f"patch table holds vertex indices outside 0..{n - 1}")
        return problems
    sorted_rows = np.sort(table, axis=1)
    repeated = (np.diff(sorted_rows, axis=1) == 0).any(axis=1)
    if repeated.any():
        problems.append(f"{int(repeated.sum())} patches list a vertex more than once (incomplete grid)")
    corners = table[:, [grid_index(0, 0, n_grid), grid_index(n_grid, 0, n_grid), grid_index(0, n_grid, n_grid)]]
    if not np.array_equal(corners, sr.base_faces):
        bad = int((corners != sr.base_faces).any(axis=1).sum())
        problems.append(f"{bad} patches whose corners are not their base face's vertices")
    in_patch = np.zeros(n, dtype=bool)
    in_patch[table.ravel()] = True
    in_patch[np.unique(sr.base_faces)] = True
    if len(sr.vertex_level) == n and not in_patch[sr.vertex_level > 0].all():
        orphans = int((~in_patch[sr.vertex_level > 0]).sum())
        problems.append(f"{orphans} subdivision vertices belong to no patch")

    # Faces per patch must be exactly the grid template of that patch (as oriented triangles).
    if len(sr.face_base) != len(sr.faces):
        problems.append(f"face_base has {len(sr.face_base)} entries for {len(sr.faces)} faces")
    else:
        expected = table[np.arange(nb)[:, None, None], sr.patch_faces()].reshape(-1, 3)
        expected_rows = np.column_stack(
            [np.repeat(np.arange(nb), n_grid * n_grid), _canonical_rotation(expected)]
        )
        actual_rows = np.column_stack([sr.face_base, _canonical_rotation(sr.faces)])
        expected_rows = np.unique(expected_rows, axis=0)
        actual_rows_u = np.unique(actual_rows, axis=0)
        if len(actual_rows_u) != len(actual_rows):
            problems.append(f"{len(actual_rows) - len(actual_rows_u)} duplicated faces")
        if len(expected_rows) != len(actual_rows_u) or not np.array_equal(expected_rows, actual_rows_u):
            combined = np.concatenate([expected_rows, actual_rows_u])
            _, counts = np.unique(combined, axis=0, return_counts=True)
            mismatched = int((counts == 1).sum())
            problems.append(
                f"faces do not match the patch grids: {mismatched} faces are missing, extra or "
                "assigned to the wrong patch"
            )

    # Shared base edges: the vertex sequences along the common side must coincide.
    sides = table[:, patch_side_indices(n_grid)]  # (nb, 3, N+1)
    sides = sides.reshape(-1, n_grid + 1)
    reverse = sides[:, 0] > sides[:, -1]
    sides = np.where(reverse[:, None], sides[:, ::-1], sides)
    keys = sides[:, [0, -1]]
    _, group, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    group = group.reshape(-1)
    order = np.argsort(group, kind="stable")
    first_of_group = np.zeros(len(counts), dtype=np.int64)
    first_of_group[1:] = np.cumsum(counts)[:-1]
    representative = sides[order[first_of_group[group]]]
    inconsistent = (representative != sides).any(axis=1)
    if inconsistent.any():
        problems.append(
            f"{int(inconsistent.sum())} patch sides disagree with a neighbouring patch on the "
            "vertices of their shared base edge"
        )

    # Valence 6 for every subdivision vertex away from boundary / non-manifold edges.
    if len(sr.vertex_level) == n and len(sr.faces):
        edges, face_counts = _edge_face_counts(sr.faces)
        valence = np.bincount(edges.ravel(), minlength=n)
        exempt = np.zeros(n, dtype=bool)
        exempt[edges[face_counts != 2].ravel()] = True
        irregular = (sr.vertex_level > 0) & ~exempt & (valence != 6)
        if irregular.any():
            first = int(np.argmax(irregular))
            problems.append(
                f"{int(irregular.sum())} non-base vertices away from the boundary do not have "
                f"valence 6 (first: vertex {first} with valence {int(valence[first])})"
            )
    return problems
