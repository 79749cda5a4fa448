"""Mesh quality report and repair for real data (§2.1).

Real meshes break the assumptions of later stages in a few recurring ways: zero-area faces
(the GALLOP semi-regular frames have coincident vertices: horse 26, camel 50, elephant 16
such faces in frame 0), duplicate vertices, boundaries, non-manifold edges (the camel
reference has 26) and vertices, several components, unreferenced vertices.
:func:`check_mesh` counts all of these; :func:`clean_mesh` removes the ones that can be
removed without changing the surface (duplicates merged, degenerate faces dropped,
unreferenced vertices dropped) and returns the index maps to carry data across.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components as _sparse_components
from scipy.spatial import cKDTree

from meshae.geometry import topology
from meshae.geometry.mesh import Mesh, face_areas  # face_areas: re-exported

__all__ = [
    "MeshReport",
    "CleanMaps",
    "check_mesh",
    "clean_mesh",
    "face_areas",
    "degenerate_faces",
    "duplicate_vertex_groups",
    "duplicate_vertex_representatives",
]

DEFAULT_AREA_TOL = 1e-10
DEFAULT_DISTANCE_TOL = 1e-10


def degenerate_faces(
    vertices: np.ndarray, faces: np.ndarray, rel_tol: float = DEFAULT_AREA_TOL
) -> np.ndarray:
    """Indices of faces with (near-)zero area or a repeated vertex index.

    A face is degenerate if its area is at most ``rel_tol`` times the mean face area (a
    relative tolerance, so the test does not depend on the mesh's units).
    """
    areas = face_areas(vertices, faces)
    threshold = rel_tol * float(areas.mean()) if areas.size else 0.0
    repeated = (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 0] == faces[:, 2])
    return np.flatnonzero((areas <= threshold) | repeated)


def duplicate_vertex_representatives(
    vertices: np.ndarray, rel_tol: float = DEFAULT_DISTANCE_TOL
) -> np.ndarray:
    """``(n,)`` for every vertex the lowest index of the vertices coinciding with it.

    Vertices closer than ``rel_tol`` times the bounding-box diagonal are joined
    (transitively, via a k-d tree and sparse connected components); a vertex with no
    duplicate is its own representative.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    n = vertices.shape[0]
    diagonal = float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0)))
    pairs = cKDTree(vertices).query_pairs(max(rel_tol * diagonal, 0.0), output_type="ndarray")
    if pairs.size == 0:
        return np.arange(n)
    graph = sp.coo_matrix((np.ones(len(pairs), dtype=np.int8), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, labels = _sparse_components(graph, directed=False)
    lowest = np.full(labels.max() + 1, n, dtype=np.int64)
    np.minimum.at(lowest, labels, np.arange(n))
    return lowest[labels]


def duplicate_vertex_groups(
    vertices: np.ndarray, rel_tol: float = DEFAULT_DISTANCE_TOL
) -> list[np.ndarray]:
    """Groups (sorted index arrays, size >= 2) of coinciding vertices, see
    :func:`duplicate_vertex_representatives`."""
    representative = duplicate_vertex_representatives(vertices, rel_tol)
    members = np.flatnonzero(np.bincount(representative, minlength=len(representative))[representative] > 1)
    if members.size == 0:
        return []
    order = np.argsort(representative[members], kind="stable")
    members = members[order]
    splits = np.flatnonzero(np.diff(representative[members])) + 1
    return [np.asarray(group, dtype=np.int64) for group in np.split(members, splits)]


@dataclass(frozen=True)
class MeshReport:
    """What :func:`check_mesh` found. Index arrays are into the checked mesh."""

    n_vertices: int
    n_faces: int
    n_degenerate_faces: int
    degenerate_faces: np.ndarray = field(repr=False)
    n_duplicate_vertices: int  # vertices that coincide with another one (all members of groups)
    duplicate_groups: list = field(repr=False)
    n_boundary_edges: int
    n_nonmanifold_edges: int
    n_nonmanifold_vertices: int
    nonmanifold_vertices: np.ndarray = field(repr=False)
    n_components: int
    n_unreferenced_vertices: int
    unreferenced_vertices: np.ndarray = field(repr=False)
    euler_characteristic: int

    @property
    def is_manifold(self) -> bool:
        """No non-manifold edges or vertices (§2.1)."""
        return self.n_nonmanifold_edges == 0 and self.n_nonmanifold_vertices == 0

    @property
    def is_closed(self) -> bool:
        """No boundary edges."""
        return self.n_boundary_edges == 0

    def summary(self) -> str:
        return (
            f"{self.n_vertices} V / {self.n_faces} F: {self.n_degenerate_faces} degenerate faces, "
            f"{self.n_duplicate_vertices} duplicate vertices in {len(self.duplicate_groups)} groups, "
            f"{self.n_boundary_edges} boundary edges, {self.n_nonmanifold_edges} non-manifold edges, "
            f"{self.n_nonmanifold_vertices} non-manifold vertices, {self.n_components} components, "
            f"{self.n_unreferenced_vertices} unreferenced vertices, chi = {self.euler_characteristic}"
        )


def check_mesh(
    mesh: Mesh, area_tol: float = DEFAULT_AREA_TOL, distance_tol: float = DEFAULT_DISTANCE_TOL
) -> MeshReport:
    """Count the defects of ``mesh`` (relative tolerances: see :func:`degenerate_faces`,
    :func:`duplicate_vertex_groups`)."""
    vertices, faces = mesh.vertices, mesh.faces
    n = vertices.shape[0]
    incidence = topology.edge_incidence(faces)
    degenerate = degenerate_faces(vertices, faces, area_tol)
    groups = duplicate_vertex_groups(vertices, distance_tol)
    nonmanifold_v = topology.nonmanifold_vertices(faces, n)
    n_components, _, _ = topology.connected_components(faces, n)
    unreferenced = np.flatnonzero(~topology.referenced_vertices(faces, n))
    return MeshReport(
        n_vertices=n,
        n_faces=faces.shape[0],
        n_degenerate_faces=int(degenerate.size),
        degenerate_faces=degenerate,
        n_duplicate_vertices=int(sum(len(g) for g in groups)),
        duplicate_groups=groups,
        n_boundary_edges=int(np.count_nonzero(incidence.face_counts == 1)),
        n_nonmanifold_edges=int(np.count_nonzero(incidence.face_counts > 2)),
        n_nonmanifold_vertices=int(nonmanifold_v.size),
        nonmanifold_vertices=nonmanifold_v,
        n_components=n_components,
        n_unreferenced_vertices=int(unreferenced.size),
        unreferenced_vertices=unreferenced,
        euler_characteristic=topology.euler_characteristic(faces),
    )


def _unique_oriented_faces(faces: np.ndarray) -> np.ndarray:
    """Mask keeping one face per vertex triple; opposite orientations cancel in pairs."""
    first = np.argmin(faces, axis=1)
    rotated = np.take_along_axis(faces, (first[:, None] + np.arange(3)[None, :]) % 3, axis=1)
    positive = rotated[:, 1] < rotated[:, 2]
    _, group = np.unique(np.sort(faces, axis=1), axis=0, return_inverse=True)
    group = group.reshape(-1)
    n_groups = int(group.max()) + 1
    net = np.bincount(group, weights=np.where(positive, 1.0, -1.0), minlength=n_groups)
    # the first face (in file order) of the majority orientation survives, if any
    wanted = np.where(net > 0, 1, np.where(net < 0, -1, 0))[group]
    candidate = np.where(positive, 1, -1) == wanted
    order = np.lexsort((np.arange(len(faces)), ~candidate, group))
    keep = np.zeros(len(faces), dtype=bool)
    starts = np.r_[0, np.flatnonzero(np.diff(group[order])) + 1]
    keep[order[starts]] = True
    return keep & candidate


@dataclass(frozen=True)
class CleanMaps:
    """Index maps between a mesh and its cleaned version.

    Attributes:
        vertex_map: ``(n_old,)`` new index of every old vertex (merged duplicates share one),
            ``-1`` for vertices dropped as unreferenced.
        new_to_old_vertex: ``(n_new,)`` the old vertex each new vertex takes its position from.
        kept_faces: ``(m_new,)`` old index of every kept face.
    """

    vertex_map: np.ndarray
    new_to_old_vertex: np.ndarray
    kept_faces: np.ndarray


def clean_mesh(
    mesh: Mesh,
    merge_duplicates: bool = True,
    drop_degenerate: bool = True,
    drop_duplicate_faces: bool = True,
    area_tol: float = DEFAULT_AREA_TOL,
    distance_tol: float = DEFAULT_DISTANCE_TOL,
) -> tuple[Mesh, CleanMaps]:
    """Merge coincident vertices, drop degenerate and duplicate faces, then unreferenced vertices.

    Duplicates are found on ``mesh.vertices`` (the reference pose); each group is merged
    into its lowest index, whose positions (also in ``frames``) are kept. Faces that repeat
    a vertex after merging, or have (near-)zero area, are dropped when ``drop_degenerate``.
    Merging the coincident vertices of a zero-area face can leave two faces on the same
    three vertices (on the GALLOP frames always with opposite orientation: a two-sided fin
    that makes its edges non-manifold); with ``drop_duplicate_faces`` such opposite pairs
    cancel and of same-orientation copies one is kept.
    Raises :class:`MeshDataError` (through :class:`Mesh`) if no face is left.
    """
    vertices, faces = mesh.vertices, mesh.faces
    n = vertices.shape[0]
    representative = (
        duplicate_vertex_representatives(vertices, distance_tol) if merge_duplicates else np.arange(n)
    )
    merged_faces = representative[faces]
    keep = np.ones(faces.shape[0], dtype=bool)
    if drop_degenerate:
        keep[degenerate_faces(vertices, merged_faces, area_tol)] = False
    if drop_duplicate_faces:
        keep &= _unique_oriented_faces(merged_faces)
    kept_faces = np.flatnonzero(keep)
    used = topology.referenced_vertices(merged_faces[keep], n) if kept_faces.size else np.zeros(n, bool)
    new_to_old = np.flatnonzero(used)
    old_to_new = np.full(n, -1, dtype=np.int64)
    old_to_new[new_to_old] = np.arange(new_to_old.size)
    vertex_map = old_to_new[representative]
    new_faces = old_to_new[merged_faces[keep]]
    frames = None if mesh.frames is None else mesh.frames[:, new_to_old]
    cleaned = Mesh(
        vertices[new_to_old], new_faces.reshape(-1, 3), frames=frames, name=mesh.name, source=mesh.source
    )
    return cleaned, CleanMaps(vertex_map=vertex_map, new_to_old_vertex=new_to_old, kept_faces=kept_faces)
