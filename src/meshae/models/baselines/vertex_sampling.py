"""The vertex sampling of MeshConv [ZWL+20] (§4.2, §8.1): strided graph sampling with
receptive fields, instead of CoMA's decimated meshes (:mod:`.sampling`).

**Centers.** Level ``i + 1`` keeps a subset of the vertices of level ``i``, the *centers*: the
vertices are visited in breadth-first order from the *latent vertices* (the vertices the user
wants in the code — the authors colour them in the template; vertex 0 by default) and one becomes
a center when no center lies within ``stride - 1`` hops of it. With ``stride = 2`` no two centers
are neighbours: a greedy maximal independent set, about a quarter of the vertices of a triangle
mesh. The latent vertices are centers on every level. (The authors' C++ ``MeshPooler`` does the
same; its breadth-first search starts from the latent vertices only, which leaves further
connected components without centers — here every component gets a start vertex.)

**Receptive fields.** Every sampled layer reads a padded neighbour table (self first, then by hop
distance, then by index; padded with the index ``n_in`` of a zero row):

* ``conv[i]`` (stride 1 at level ``i``): each vertex and its one ring;
* ``pool[i]`` (level ``i`` → ``i + 1``): the level-``i`` vertices within ``radius_pool`` hops of each center;
* ``unpool[i]`` (level ``i + 1`` → ``i``): the centers within ``radius_unpool`` hops of each
  level-``i`` vertex — the transpose of the same relation, as the authors' ``unpool_map``.

The graph of level ``i + 1`` joins two centers within ``stride + 1`` hops of each other on level
``i`` (the authors' ``center_center_map``). The hierarchy depends only on the faces and the
settings; it is cached on disk by content and kept in a model's state. Construction is
vectorized with sparse matrix powers; only the greedy selection is a loop, compiled (numba).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np
import scipy.sparse as sp
import torch
from scipy.sparse.csgraph import breadth_first_order, connected_components

from meshae.errors import MeshDataError
from meshae.paths import cache_dir
from meshae.utils.cache import NpzCache, content_hash

__all__ = ["VertexSamplingHierarchy", "vertex_sampling_hierarchy", "greedy_centers", "hop_distances",
           "neighbor_table", "VERTEX_SAMPLING_CACHE_VERSION"]

VERTEX_SAMPLING_CACHE_VERSION = 1
CACHE_NAMESPACE = "vertex-sampling"


def _adjacency(faces: np.ndarray, n_vertices: int) -> sp.csr_matrix:
    """Symmetric 0/1 vertex adjacency of a triangle list, without the diagonal."""
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    pairs = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    rows = np.concatenate([pairs[:, 0], pairs[:, 1]])
    cols = np.concatenate([pairs[:, 1], pairs[:, 0]])
    matrix = sp.csr_matrix((np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(n_vertices, n_vertices))
    matrix.data[:] = 1
    return matrix


def hop_distances(adjacency: sp.csr_matrix, sources: np.ndarray, radius: int) -> sp.csr_matrix:
    """``(len(sources), n)`` sparse matrix holding ``1 + hops`` from every source to every vertex
    within ``radius`` hops (the source itself: 1), so that zero means "farther"."""
    n = adjacency.shape[0]
    step = (adjacency + sp.identity(n, dtype=np.int8, format="csr")).astype(bool).astype(np.int8).tocsr()
    reached = sp.csr_matrix((np.ones(len(sources), dtype=np.int8), (np.arange(len(sources)), sources)),
                            shape=(len(sources), n))
    distance = reached.astype(np.int32)
    for hop in range(1, radius + 1):
        grown = (reached @ step).astype(bool).astype(np.int8).tocsr()
        new = (grown - reached).astype(bool).astype(np.int32)
        distance = distance + new * (hop + 1)
        reached = grown
    distance.eliminate_zeros()
    return distance.tocsr()


def neighbor_table(distance: sp.csr_matrix, pad: int) -> np.ndarray:
    """Padded ``(rows, N_max)`` table of the non-zeros of every row, ordered by distance then
    index; empty slots hold ``pad``."""
    coo = distance.tocoo()
    order = np.lexsort((coo.col, coo.data, coo.row))
    rows, cols = coo.row[order], coo.col[order]
    counts = np.bincount(rows, minlength=distance.shape[0])
    if np.any(counts == 0):
        raise MeshDataError(f"{int(np.sum(counts == 0))} vertices have an empty receptive field")
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    slots = np.arange(len(rows)) - starts[rows]
    table = np.full((distance.shape[0], int(counts.max())), pad, dtype=np.int64)
    table[rows, slots] = cols
    return table


_GREEDY_KERNEL = None


def _greedy_kernel():
    """The compiled greedy selection (numba; compiled once per process, cached on disk)."""
    global _GREEDY_KERNEL
    if _GREEDY_KERNEL is not None:
        return _GREEDY_KERNEL
    from meshae.utils.numba_cache import use_repository_numba_cache

    use_repository_numba_cache()
    import numba

    @numba.njit(cache=True, nogil=True)
    def select(order, indptr, indices, is_center):  # pragma: no cover - compiled
        for v in order:
            if is_center[v]:
                continue
            free = True
            for p in range(indptr[v], indptr[v + 1]):
                if is_center[indices[p]]:
                    free = False
                    break
            if free:
                is_center[v] = True
        return is_center

    _GREEDY_KERNEL = select
    return select


def greedy_centers(adjacency: sp.csr_matrix, stride: int, seeds: Sequence[int]) -> np.ndarray:
    """Sorted centers of one sampling step (module docstring): breadth-first order from
    ``seeds`` (every connected component without a seed starts at its smallest vertex), a
    vertex kept when no kept vertex lies within ``stride - 1`` hops."""
    n = adjacency.shape[0]
    seeds = np.unique(np.asarray(seeds, dtype=np.int64))
    if seeds.size and (seeds.min() < 0 or seeds.max() >= n):
        raise ValueError(f"latent vertices {seeds.tolist()} lie outside 0..{n - 1}")
    n_components, labels = connected_components(adjacency, directed=False)
    starts = np.unique(np.concatenate([seeds, [np.flatnonzero(labels == c)[0] for c in
                                              np.setdiff1d(np.arange(n_components), labels[seeds])]]).astype(np.int64))
    # one search from a virtual vertex joined to every start: a multi-source breadth-first order
    virtual = sp.csr_matrix((np.ones(len(starts), dtype=np.int8), (np.full(len(starts), n), starts)), shape=(n + 1, n + 1))
    graph = sp.bmat([[adjacency, None], [None, sp.csr_matrix((1, 1), dtype=np.int8)]], format="csr") + virtual
    order = breadth_first_order(graph + graph.T, n, directed=False, return_predecessors=False)[1:]
    is_center = np.zeros(n, dtype=np.bool_)
    is_center[seeds] = True
    if stride > 1:
        exclusion = hop_distances(adjacency, np.arange(n), stride - 1)
        _greedy_kernel()(order.astype(np.int64), exclusion.indptr.astype(np.int64), exclusion.indices.astype(np.int64),
                         is_center)
    else:
        is_center[:] = True
    return np.flatnonzero(is_center)


@dataclass
class VertexSamplingHierarchy:
    """Levels ``0 .. L`` of a MeshConv sampling (module docstring).

    Attributes:
        sizes: vertex count of every level (``L + 1``).
        centers: ``L`` arrays: level-``i`` index of every level-``i + 1`` vertex.
        conv: ``L + 1`` tables ``(n_i, N)``: one ring (self first) of every level-``i`` vertex, padded with ``n_i``.
        pool: ``L`` tables ``(n_{i+1}, N)`` of level-``i`` vertices, padded with ``n_i``.
        unpool: ``L`` tables ``(n_i, N)`` of level-``i + 1`` vertices, padded with ``n_{i+1}``.
        latent_vertices: the template indices kept in the code (centers on every level).
        params: the settings (stride, radius_pool, radius_unpool).
    """

    sizes: list[int]
    centers: list[np.ndarray]
    conv: list[np.ndarray]
    pool: list[np.ndarray]
    unpool: list[np.ndarray]
    latent_vertices: np.ndarray
    params: dict[str, int]

    @property
    def n_levels(self) -> int:
        return len(self.centers)

    def template_index(self, level: int) -> np.ndarray:
        """Template (level 0) index of every level-``level`` vertex."""
        index = np.arange(self.sizes[0])
        for i in range(level):
            index = index[self.centers[i]]
        return index

    def to_arrays(self) -> dict[str, np.ndarray]:
        arrays = {"sizes": np.asarray(self.sizes, dtype=np.int64), "latent_vertices": self.latent_vertices,
                  "params": np.asarray([self.params["stride"], self.params["radius_pool"], self.params["radius_unpool"]])}
        for i in range(self.n_levels):
            arrays[f"centers_{i}"], arrays[f"pool_{i}"], arrays[f"unpool_{i}"] = self.centers[i], self.pool[i], self.unpool[i]
        for i in range(self.n_levels + 1):
            arrays[f"conv_{i}"] = self.conv[i]
        return arrays

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, Any]) -> "VertexSamplingHierarchy":
        def get(name):
            value = arrays[name]
            return (value.numpy() if torch.is_tensor(value) else np.asarray(value)).astype(np.int64)

        sizes = get("sizes").tolist()
        levels = len(sizes) - 1
        stride, radius_pool, radius_unpool = get("params").tolist()
        return cls(sizes=sizes, centers=[get(f"centers_{i}") for i in range(levels)],
                   conv=[get(f"conv_{i}") for i in range(levels + 1)], pool=[get(f"pool_{i}") for i in range(levels)],
                   unpool=[get(f"unpool_{i}") for i in range(levels)], latent_vertices=get("latent_vertices"),
                   params={"stride": stride, "radius_pool": radius_pool, "radius_unpool": radius_unpool})


def _compute(faces: np.ndarray, n_vertices: int, levels: int, stride: int, radius_pool: int, radius_unpool: int,
             latent_vertices: np.ndarray) -> VertexSamplingHierarchy:
    adjacency = _adjacency(faces, n_vertices)
    seeds = latent_vertices.copy()
    sizes, centers_all, conv, pool, unpool = [n_vertices], [], [], [], []
    for level in range(levels):
        n = adjacency.shape[0]
        conv.append(neighbor_table(hop_distances(adjacency, np.arange(n), 1), pad=n))
        centers = greedy_centers(adjacency, stride, seeds)
        if len(centers) == n:
            raise MeshDataError(f"sampling level {level + 1} keeps all {n} vertices (stride {stride}): the graph has no edges")
        pool.append(neighbor_table(hop_distances(adjacency, centers, radius_pool), pad=n))
        unpool.append(neighbor_table(hop_distances(adjacency, centers, radius_unpool).T.tocsr(), pad=len(centers)))
        near = hop_distances(adjacency, centers, stride + 1 if stride > 1 else stride)[:, centers]
        adjacency = near.astype(bool).astype(np.int8).tocsr()
        adjacency.setdiag(0)
        adjacency.eliminate_zeros()
        seeds = np.searchsorted(centers, seeds)
        centers_all.append(centers)
        sizes.append(len(centers))
    conv.append(neighbor_table(hop_distances(adjacency, np.arange(adjacency.shape[0]), 1), pad=adjacency.shape[0]))
    return VertexSamplingHierarchy(sizes, centers_all, conv, pool, unpool, latent_vertices,
                                   {"stride": stride, "radius_pool": radius_pool, "radius_unpool": radius_unpool})


def vertex_sampling_hierarchy(faces: np.ndarray, n_vertices: int, levels: int = 2, stride: int = 2,
                              radius_pool: int = 2, radius_unpool: int = 2, latent_vertices: Sequence[int] = (0,),
                              cache: bool = True) -> VertexSamplingHierarchy:
    """The MeshConv sampling of a mesh (module docstring), cached by content.

    Args:
        faces: ``(m, 3)`` faces of the connectivity.
        n_vertices: its vertex count (vertices in no face form their own components).
        levels: sampling steps ``L``.
        stride: hop distance between centers (the authors use 2).
        radius_pool, radius_unpool: receptive field radii in hops (the authors: 2 with stride 2).
        latent_vertices: template vertices that must stay in the code.
        cache: load from / store to the disk cache.
    """
    faces = np.asarray(faces, dtype=np.int64)
    if faces.ndim != 2 or faces.shape[1] != 3:
        raise ValueError(f"vertex_sampling_hierarchy needs faces (m, 3), got {faces.shape}")
    if faces.size and (faces.min() < 0 or faces.max() >= n_vertices):
        raise MeshDataError(f"faces index vertices outside 0..{n_vertices - 1}")
    if levels < 1 or stride < 1 or radius_pool < 0 or radius_unpool < stride - 1:
        raise ValueError(f"need levels >= 1, stride >= 1, radius_pool >= 0 and radius_unpool >= stride - 1 (every vertex "
                         f"within reach of a center); got {levels}, {stride}, {radius_pool}, {radius_unpool}")
    latent = np.unique(np.asarray(latent_vertices, dtype=np.int64))
    settings = dict(levels=int(levels), stride=int(stride), radius_pool=int(radius_pool), radius_unpool=int(radius_unpool))

    def compute() -> dict[str, np.ndarray]:
        return _compute(faces, int(n_vertices), latent_vertices=latent, **settings).to_arrays()

    if not cache:
        return VertexSamplingHierarchy.from_arrays(compute())
    key = content_hash(faces, latent, params={**settings, "n": int(n_vertices), "version": VERTEX_SAMPLING_CACHE_VERSION})
    return VertexSamplingHierarchy.from_arrays(NpzCache(cache_dir(), CACHE_NAMESPACE).get_or_compute(key, compute))
