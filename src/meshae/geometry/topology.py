"""Mesh connectivity: edges, incidence, manifoldness, r-ring neighbourhoods, components (§2.1).

Everything here is computed from the face array alone (plus the vertex count) with numpy and
``scipy.sparse``; no Python loop runs over all vertices or faces. Definitions follow §2.1
(Definition 1): edges are unordered vertex pairs of a face; an edge with one incident face
is a *boundary edge*; a mesh is a manifold (surface) mesh if every edge has at most two
incident faces, so an edge with more than two is a *non-manifold edge*. A *non-manifold
vertex* is one whose incident faces form more than one edge-connected fan (e.g. the apex
where two cones touch); vertices on a non-manifold edge are not counted again here, the
edge is already reported.

libigl offers some of this (``igl.boundary_loop_all``, ``igl.facet_components``) but assumes
edge-manifold input and does not give fan counts, so the incidence structures are built
here by hand on sparse matrices; they accept any triangle soup, including the non-manifold
GALLOP camel.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components as _sparse_components

__all__ = [
    "EdgeIncidence",
    "edge_incidence",
    "edges",
    "boundary_edges",
    "nonmanifold_edges",
    "nonmanifold_vertices",
    "adjacency_matrix",
    "vertex_neighbors",
    "ring_matrix",
    "ring_neighbors",
    "valences",
    "connected_components",
    "boundary_loops",
    "euler_characteristic",
    "referenced_vertices",
]

# local vertex pairs (i, j) of the three edges of a face, in order
_FACE_EDGE_CORNERS = np.array([[0, 1], [1, 2], [2, 0]])


def _as_faces(faces: np.ndarray) -> np.ndarray:
    faces = np.asarray(faces)
    if faces.ndim != 2 or faces.shape[1] != 3:
        raise ValueError(f"faces must have shape (m, 3), got {faces.shape}")
    return faces.astype(np.int64, copy=False)


def _vertex_count(faces: np.ndarray, n_vertices: int | None) -> int:
    needed = int(faces.max()) + 1 if faces.size else 0
    if n_vertices is None:
        return needed
    if n_vertices < needed:
        raise ValueError(f"faces reference vertex {needed - 1} but n_vertices is {n_vertices}")
    return int(n_vertices)


@dataclass(frozen=True)
class EdgeIncidence:
    """Unique undirected edges of a face array and how faces use them.

    Attributes:
        edges: ``(E, 2)`` int64, each row sorted (``edges[:, 0] < edges[:, 1]``), rows in
            lexicographic order.
        face_counts: ``(E,)`` number of faces incident to each edge.
        face_edges: ``(m, 3)`` index into ``edges`` of face edge ``(f[0],f[1])``,
            ``(f[1],f[2])``, ``(f[2],f[0])``; ``-1`` where a face repeats a vertex index
            (a collapsed edge, no edge of the mesh).
    """

    edges: np.ndarray
    face_counts: np.ndarray
    face_edges: np.ndarray


def edge_incidence(faces: np.ndarray) -> EdgeIncidence:
    """Unique undirected edges (Definition 1) with their edge-face incidence counts."""
    faces = _as_faces(faces)
    half = faces[:, _FACE_EDGE_CORNERS].reshape(-1, 2)  # (3m, 2) directed half-edges
    undirected = np.sort(half, axis=1)
    valid = undirected[:, 0] != undirected[:, 1]
    # one int64 key per undirected edge: a 1-D unique is much faster than unique(axis=0)
    stride = int(faces.max()) + 1 if faces.size else 1
    keys = undirected[valid, 0] * stride + undirected[valid, 1]
    unique_keys, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    face_edges = np.full(half.shape[0], -1, dtype=np.int64)
    face_edges[valid] = inverse.reshape(-1)
    unique = np.stack([unique_keys // stride, unique_keys % stride], axis=1)
    return EdgeIncidence(
        edges=unique.astype(np.int64).reshape(-1, 2),
        face_counts=counts.astype(np.int64),
        face_edges=face_edges.reshape(-1, 3),
    )


def edges(faces: np.ndarray) -> np.ndarray:
    """``(E, 2)`` unique undirected edges, each row sorted, rows sorted."""
    return edge_incidence(faces).edges


def boundary_edges(faces: np.ndarray) -> np.ndarray:
    """``(B, 2)`` edges with exactly one incident face (§2.1)."""
    incidence = edge_incidence(faces)
    return incidence.edges[incidence.face_counts == 1]


def nonmanifold_edges(faces: np.ndarray) -> np.ndarray:
    """``(K, 2)`` edges with more than two incident faces (§2.1)."""
    incidence = edge_incidence(faces)
    return incidence.edges[incidence.face_counts > 2]


def nonmanifold_vertices(faces: np.ndarray, n_vertices: int | None = None) -> np.ndarray:
    """Indices of vertices whose incident faces form more than one fan.

    Graph on the face *corners* (face f, vertex v): the two corners at v of two faces that
    share an edge through v are joined (through one hub node per edge endpoint, so edges
    with any number of faces work). The connected components of that graph, restricted to
    the corners of one vertex, are its fans; a vertex with two or more is non-manifold.
    """
    faces = _as_faces(faces)
    n_vertices = _vertex_count(faces, n_vertices)
    incidence = edge_incidence(faces)
    m = faces.shape[0]
    n_edges = incidence.edges.shape[0]
    corner_id = np.arange(3 * m).reshape(m, 3)
    # every face edge (slot i: corners i and i+1) links its two corners to the hubs
    # (edge, first endpoint) and (edge, second endpoint) of the sorted edge
    slot_edge = incidence.face_edges  # (m, 3)
    valid = slot_edge >= 0
    a_local = _FACE_EDGE_CORNERS[:, 0][None, :].repeat(m, 0)
    b_local = _FACE_EDGE_CORNERS[:, 1][None, :].repeat(m, 0)
    a_vertex = np.take_along_axis(faces, a_local, 1)
    b_vertex = np.take_along_axis(faces, b_local, 1)
    a_corner = np.take_along_axis(corner_id, a_local, 1)
    b_corner = np.take_along_axis(corner_id, b_local, 1)
    edge_index = np.where(valid, slot_edge, 0)
    low_is_a = a_vertex < b_vertex  # does corner a sit at edges[e, 0]?
    hub_a = 3 * m + 2 * edge_index + np.where(low_is_a, 0, 1)
    hub_b = 3 * m + 2 * edge_index + np.where(low_is_a, 1, 0)
    rows = np.concatenate([a_corner[valid], b_corner[valid]])
    cols = np.concatenate([hub_a[valid], hub_b[valid]])
    n_nodes = 3 * m + 2 * n_edges
    graph = sp.coo_matrix((np.ones(rows.size, dtype=np.int8), (rows, cols)), shape=(n_nodes, n_nodes))
    _, labels = _sparse_components(graph, directed=False)
    corner_vertex = faces.reshape(-1)
    corner_label = labels[: 3 * m]
    fan_keys = np.unique(corner_vertex * (int(corner_label.max()) + 1) + corner_label)
    fans_per_vertex = np.bincount(fan_keys // (int(corner_label.max()) + 1), minlength=n_vertices)
    return np.flatnonzero(fans_per_vertex > 1)


def adjacency_matrix(faces: np.ndarray, n_vertices: int | None = None) -> sp.csr_matrix:
    """Symmetric ``(n, n)`` CSR adjacency A with ``A_ij = 1`` for every edge (§2.1)."""
    faces = _as_faces(faces)
    n_vertices = _vertex_count(faces, n_vertices)
    edge_list = edges(faces)
    rows = np.concatenate([edge_list[:, 0], edge_list[:, 1]])
    cols = np.concatenate([edge_list[:, 1], edge_list[:, 0]])
    adjacency = sp.csr_matrix(
        (np.ones(rows.size, dtype=np.float64), (rows, cols)), shape=(n_vertices, n_vertices)
    )
    adjacency.sort_indices()
    return adjacency


def vertex_neighbors(adjacency: sp.spmatrix, vertex: int) -> np.ndarray:
    """Sorted one-ring N_1(v) of ``vertex``, read from a CSR adjacency (eq. 2.1, r = 1)."""
    adjacency = sp.csr_matrix(adjacency)
    if not 0 <= vertex < adjacency.shape[0]:
        raise IndexError(f"vertex {vertex} out of range for {adjacency.shape[0]} vertices")
    start, stop = adjacency.indptr[vertex], adjacency.indptr[vertex + 1]
    return np.sort(adjacency.indices[start:stop])


def ring_matrix(adjacency: sp.spmatrix, r: int) -> sp.csr_matrix:
    """Boolean ``(n, n)`` matrix R with ``R_vw`` true iff ``w`` is in N_r(v) (eq. 2.1).

    ``w`` is within ``r`` edges of ``v`` iff ``((A + I)^r)_vw != 0``; the diagonal is removed
    since N_r(v) excludes v. The pattern densifies quickly with r: use small r.
    """
    if r < 1:
        raise ValueError(f"ring radius r must be >= 1, got {r}")
    n = adjacency.shape[0]
    step = (sp.csr_matrix(adjacency, dtype=bool) + sp.identity(n, dtype=bool, format="csr")).tocsr()
    reach = step
    for _ in range(r - 1):  # r sparse products, not a loop over vertices
        reach = (reach @ step).astype(bool)
    reach = reach.tocoo()
    off_diagonal = reach.row != reach.col
    ring = sp.csr_matrix(
        (np.ones(int(off_diagonal.sum()), dtype=bool), (reach.row[off_diagonal], reach.col[off_diagonal])),
        shape=(n, n),
    )
    ring.sort_indices()
    return ring


def ring_neighbors(adjacency: sp.spmatrix, vertex: int, r: int) -> np.ndarray:
    """Sorted N_r(v) for one vertex (eq. 2.1) by r sparse matrix-vector products."""
    if r < 1:
        raise ValueError(f"ring radius r must be >= 1, got {r}")
    adjacency = sp.csr_matrix(adjacency)
    n = adjacency.shape[0]
    if not 0 <= vertex < n:
        raise IndexError(f"vertex {vertex} out of range for {n} vertices")
    reached = np.zeros(n, dtype=bool)
    reached[vertex] = True
    for _ in range(r):
        reached = reached | (adjacency.T @ reached.astype(np.float64) > 0)
    reached[vertex] = False
    return np.flatnonzero(reached)


def valences(adjacency: sp.spmatrix) -> np.ndarray:
    """Vertex degrees |N_1(v)| (§2.1), the diagonal of D."""
    adjacency = sp.csr_matrix(adjacency)
    return np.diff(adjacency.indptr).astype(np.int64)


def referenced_vertices(faces: np.ndarray, n_vertices: int | None = None) -> np.ndarray:
    """Boolean mask of the vertices that at least one face uses."""
    faces = _as_faces(faces)
    n_vertices = _vertex_count(faces, n_vertices)
    mask = np.zeros(n_vertices, dtype=bool)
    mask[faces.reshape(-1)] = True
    return mask


def connected_components(
    faces: np.ndarray, n_vertices: int | None = None
) -> tuple[int, np.ndarray, np.ndarray]:
    """Edge-connected components of the mesh.

    Returns:
        ``(n_components, vertex_labels (n,), face_labels (m,))``; labels are ``0..n_components-1``
        in order of first appearance in the face array, unreferenced vertices get ``-1`` and
        do not count as components.
    """
    faces = _as_faces(faces)
    n_vertices = _vertex_count(faces, n_vertices)
    m = faces.shape[0]
    # faces joined to their vertices: a bipartite graph whose components are the mesh's
    rows = np.repeat(np.arange(m), 3)
    cols = m + faces.reshape(-1)
    graph = sp.coo_matrix(
        (np.ones(rows.size, dtype=np.int8), (rows, cols)), shape=(m + n_vertices, m + n_vertices)
    )
    _, labels = _sparse_components(graph, directed=False)
    face_raw = labels[:m]
    order, face_labels = np.unique(face_raw, return_inverse=True)
    # relabel by first appearance in the face array
    first = np.full(order.size, m, dtype=np.int64)
    np.minimum.at(first, face_labels, np.arange(m))
    rank = np.empty(order.size, dtype=np.int64)
    rank[np.argsort(first)] = np.arange(order.size)
    face_labels = rank[face_labels]
    lookup = np.full(labels.max() + 1, -1, dtype=np.int64)
    lookup[order] = rank
    vertex_labels = lookup[labels[m:]]
    vertex_labels[~referenced_vertices(faces, n_vertices)] = -1
    return int(order.size), vertex_labels, face_labels


def boundary_loops(faces: np.ndarray) -> list[np.ndarray]:
    """Boundary loops (and open boundary chains), each a vertex array in the faces' orientation.

    Boundary half-edges (those whose undirected edge has one face) are chained head to tail
    until the walk returns to its start (a closed loop, first vertex not repeated) or finds
    no unused outgoing boundary half-edge (an open chain, both end vertices listed; it
    happens where a boundary runs into a non-manifold edge, as on the GALLOP camel). Every
    boundary edge is used exactly once. The walk visits boundary vertices only (a short
    Python loop); libigl's ``boundary_loop_all`` is not used since it needs a manifold mesh.
    """
    faces = _as_faces(faces)
    incidence = edge_incidence(faces)
    half = faces[:, _FACE_EDGE_CORNERS].reshape(-1, 2)
    slot = incidence.face_edges.reshape(-1)
    on_boundary = (slot >= 0) & (incidence.face_counts[np.maximum(slot, 0)] == 1)
    boundary_half = half[on_boundary]
    if boundary_half.size == 0:
        return []
    outgoing: dict[int, list[int]] = {}
    for index, tail in enumerate(boundary_half[:, 0].tolist()):
        outgoing.setdefault(tail, []).append(index)
    heads = set(boundary_half[:, 1].tolist())
    # open chains start where no boundary half-edge arrives; then the closed loops
    first_tails = sorted(t for t in outgoing if t not in heads) + sorted(t for t in outgoing if t in heads)
    used = np.zeros(len(boundary_half), dtype=bool)
    loops: list[np.ndarray] = []
    for start in first_tails:
        while outgoing[start]:
            index = outgoing[start].pop()
            if used[index]:
                continue
            chain = [start]
            while True:
                used[index] = True
                current = int(boundary_half[index, 1])
                if current == start:
                    break
                chain.append(current)
                candidates = [i for i in outgoing.get(current, []) if not used[i]]
                if not candidates:
                    break
                index = candidates[0]
                outgoing[current].remove(index)
            loops.append(np.asarray(chain, dtype=np.int64))
    return loops


def euler_characteristic(faces: np.ndarray) -> int:
    """chi = V - E + F over the referenced vertices (2 for a closed genus-0 surface)."""
    faces = _as_faces(faces)
    n_used = int(np.unique(faces).size)
    return n_used - int(edges(faces).shape[0]) + int(faces.shape[0])
