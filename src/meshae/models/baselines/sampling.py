"""The mesh down- and up-sampling hierarchy of CoMA [RBSB18] and Neural3DMM [BBP+19] (§4.2, §8.1),
and the base class of the two models built on it.

**Hierarchy.** Starting from the template mesh ``M_0`` of one connectivity, every level is a
quadric-error decimation of the previous one by a factor ``f_i`` — to ``ceil(n_i / f_i)``
vertices, the ``n_verts_desired`` of the authors' ``mesh_sampling.generate_transform_matrices``
(CoMA's ``ds_factors = [4, 4, 4, 4]``, also Neural3DMM's). As in the authors' decimator the
coarse mesh keeps a *subset* of the fine vertices at their *original* positions, and two sparse
matrices connect the levels:

* ``D_i`` (``n_{i+1} × n_i``): one 1 per row, selecting the kept vertex — down-sampling;
* ``U_i`` (``n_i × n_{i+1}``): row ``v`` holds the barycentric coordinates of fine vertex ``v``'s
  closest point on the coarse mesh, on the three corners of that coarse face (the authors'
  ``setup_deformation_transfer``); a kept vertex gets exactly ``1`` on itself — up-sampling.

Every row of either matrix sums to one, so a constant function stays constant both ways.

**Decimation (our tooling).** The authors collapse edges in Python (psbody's
``qslim_decimator_transformer``). We use libigl's QEM decimation ``igl.qslim`` [Garland–Heckbert]
and keep, for every output vertex, its birth vertex (the fourth value of libigl 2.6's
``(U, G, J, I)``) at its original position; libigl's own optimal placement is discarded. Its
stopping rule counts faces, so the face budget is bisected until the vertex count reaches the
target: exactly ``ceil(n_i / f_i)`` whenever a budget gives it (all GALLOP animals and SYN in our
tests), else the nearest count above. libigl needs an edge-manifold mesh: non-manifold edges and
vertices (the camel has 26 such edges, from 14 doubled faces) are split first
(``igl.split_nonmanifold``) and the copies merged back afterwards, so the levels live on the
original vertices. A level needs at least three vertices: a factor that asks for fewer raises
(the thesis's SYN CoMA, 25,901 parameters in Table 8.5, matches a 10-vertex coarsest level —
factors ``[2, 2, 2, 2]`` on the 153-vertex triangle — not ``[4, 4, 4, 4]``, which would need a
1-vertex level).

The hierarchy depends only on the template's positions and faces and the factors; it is cached
on disk under a content key (:class:`meshae.utils.cache.NpzCache` in
:func:`meshae.paths.cache_dir`), and a model also keeps it in its state dict, so a loaded model
never recomputes it (and cannot get a different one on another machine).

**Models.** :class:`HierarchicalMeshAutoencoder` is what the baselines on a fixed hierarchy
share (CoMA, Neural3DMM, and MeshConv with its own vertex sampling, :mod:`.vertex_sampling`): one
connectivity, the hierarchy of its template built in :meth:`build_context` (where the network,
whose layers depend on the levels' sizes, is created — so a fresh model has its parameters as
soon as it knows its mesh, and a bundle's ``load_state_dict`` recreates them from the saved
hierarchy before filling them), and the baselines' normalization of §8.1: every mesh to zero
mean and unit standard deviation as a whole (not per vertex, as the authors do, which §8.1 calls
inappropriate for learning deformations). :class:`SampledMeshAutoencoder` adds this module's QEM
hierarchy (CoMA, Neural3DMM).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np
import scipy.sparse as sp
import torch
from torch import nn

from meshae.errors import MeshDataError
from meshae.models.base import ConnectivityInfo
from meshae.models.fc_ae import StandardizedMeshAutoencoder
from meshae.paths import cache_dir
from meshae.utils.cache import NpzCache, content_hash

__all__ = [
    "MeshHierarchy", "mesh_hierarchy", "decimate_to_vertex_count", "upsampling_weights", "barycentric_weights",
    "mesh_edges", "Resampling", "HierarchicalMeshAutoencoder", "SampledMeshAutoencoder", "MIN_LEVEL_VERTICES", "SAMPLING_CACHE_VERSION",
]

SAMPLING_CACHE_VERSION = 1
CACHE_NAMESPACE = "mesh-sampling"
MIN_LEVEL_VERTICES = 3  # one triangle


# --------------------------------------------------------------------------- geometry helpers


def mesh_edges(faces: np.ndarray) -> np.ndarray:
    """Unique undirected edges ``(E, 2)`` (``i < j``) of a triangle list."""
    faces = np.asarray(faces, dtype=np.int64)
    pairs = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    pairs = np.sort(pairs, axis=1)
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    return np.unique(pairs, axis=0)


def _proper_faces(faces: np.ndarray) -> np.ndarray:
    """Faces with three distinct vertices, each vertex set once (first occurrence, order kept)."""
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    distinct = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    faces = faces[distinct]
    if len(faces) == 0:
        return faces
    _, first = np.unique(np.sort(faces, axis=1), axis=0, return_index=True)
    return faces[np.sort(first)]


def barycentric_weights(points: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Barycentric coordinates ``(n, 3)`` of ``points (n, 3)`` in triangles ``corners (n, 3, 3)``.

    Clipped to ``[0, 1]`` and renormalized (the points are closest points, so on the triangle up
    to round-off). A degenerate triangle (zero area; libigl returns NaN there) gives weight 1 to
    its corner nearest the point.
    """
    a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
    e0, e1, ep = b - a, c - a, points - a
    d00, d01, d11 = (e0 * e0).sum(1), (e0 * e1).sum(1), (e1 * e1).sum(1)
    d20, d21 = (ep * e0).sum(1), (ep * e1).sum(1)
    gram = d00 * d11 - d01 * d01
    scale = np.maximum(d00 * d11, 1e-300)
    proper = gram > 1e-12 * scale
    safe = np.where(proper, gram, 1.0)
    v = (d11 * d20 - d01 * d21) / safe
    w = (d00 * d21 - d01 * d20) / safe
    weights = np.clip(np.stack([1.0 - v - w, v, w], axis=1), 0.0, None)
    total = weights.sum(1, keepdims=True)
    weights = weights / np.where(total > 0, total, 1.0)
    nearest = np.argmin(((corners - points[:, None, :]) ** 2).sum(-1), axis=1)
    fallback = np.zeros_like(weights)
    fallback[np.arange(len(points)), nearest] = 1.0
    bad = ~proper | (total[:, 0] <= 0)
    weights[bad] = fallback[bad]
    return weights


# --------------------------------------------------------------------------- decimation


def _qslim_birth_vertices(vertices: np.ndarray, faces: np.ndarray, origin: np.ndarray, max_faces: int):
    """``igl.qslim`` to at most ``max_faces`` faces: the kept original vertices (sorted) and the
    coarse faces on them (merged split copies, degenerate and repeated faces dropped)."""
    import igl  # imported where used: ``import meshae.models`` stays light

    _, coarse_faces, _, birth = igl.qslim(vertices, faces, int(max_faces))
    if len(birth) == 0:
        raise MeshDataError("igl.qslim returned an empty mesh (is the input edge-manifold and consistently oriented?)")
    kept, compact = np.unique(origin[np.asarray(birth, dtype=np.int64)], return_inverse=True)
    coarse_faces = _proper_faces(compact[np.asarray(coarse_faces, dtype=np.int64)])
    used = np.unique(coarse_faces)
    if len(used) < len(kept):  # a kept vertex lost all its faces when split copies merged
        relabel = -np.ones(len(kept), dtype=np.int64)
        relabel[used] = np.arange(len(used))
        kept, coarse_faces = kept[used], relabel[coarse_faces]
    return kept, coarse_faces


def decimate_to_vertex_count(vertices: np.ndarray, faces: np.ndarray, n_target: int) -> tuple[np.ndarray, np.ndarray]:
    """Quadric decimation of ``(vertices, faces)`` to ``n_target`` vertices (see the module docstring).

    Returns:
        ``kept (n_c,)`` sorted indices of the input vertices that survive (coarse vertex ``j`` is
        input vertex ``kept[j]``, at its original position) and ``coarse_faces (m_c, 3)`` on them.
        ``n_c == n_target`` when some face budget reaches it, else the smallest count above.

    Raises:
        ValueError: ``n_target`` is below :data:`MIN_LEVEL_VERTICES` or not below the vertex count.
        MeshDataError: libigl cannot decimate the mesh.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = _proper_faces(faces)
    n_used = len(np.unique(faces))
    if n_target < MIN_LEVEL_VERTICES:
        raise ValueError(f"a mesh level needs at least {MIN_LEVEL_VERTICES} vertices (one triangle); decimating "
                         f"{n_used} vertices to {n_target} is not possible: use smaller downsampling factors or fewer levels")
    if n_target >= n_used:
        raise ValueError(f"decimation target {n_target} must be below the mesh's {n_used} vertices")
    import igl

    split_faces, origin = igl.split_nonmanifold(faces)
    split_faces = np.asarray(split_faces, dtype=np.int64)
    origin = np.asarray(origin, dtype=np.int64)
    split_vertices = np.ascontiguousarray(vertices[origin])
    n_faces = len(split_faces)
    results: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def reaches(budget: int) -> bool:
        if budget not in results:
            results[budget] = _qslim_birth_vertices(split_vertices, split_faces, origin, budget)
        return len(results[budget][0]) >= n_target

    # The smallest face budget whose vertex count reaches n_target (counts grow with the budget).
    # First guess: an interior edge collapse removes one vertex and two faces, so a closed mesh
    # needs exactly n_faces - 2 (n - n_target) faces; then gallop outwards and bisect.
    guess = int(np.clip(n_faces - 2 * (n_used - n_target), 1, n_faces))
    step = 8
    if reaches(guess) and len(results[guess][0]) == n_target:
        return results[guess]
    if reaches(guess):
        high, low = guess, guess - step
        while low > 1 and reaches(low):
            high, step = low, 2 * step
            low = guess - step
        low = max(low, 1)
    else:
        low, high = guess, guess + step
        while high < n_faces and not reaches(high):
            low, step = high, 2 * step
            high = guess + step
        high = min(high, n_faces)
        if not reaches(high):
            raise MeshDataError(f"igl.qslim could not keep {n_target} of {n_used} vertices")
    if low >= 1 and reaches(low):  # low == 1 reached the target already
        high = low
    while high - low > 1:
        middle = (low + high) // 2
        if reaches(middle):
            if len(results[middle][0]) == n_target:
                return results[middle]
            high = middle
        else:
            low = middle
    return results[high]


def upsampling_weights(fine_vertices: np.ndarray, coarse_vertices: np.ndarray, coarse_faces: np.ndarray,
                       kept: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows of ``U``: for every fine vertex the three corners ``(n, 3)`` of its closest coarse face
    and its barycentric weights ``(n, 3)`` there; a kept vertex (``kept[j]``) gets ``(j, j, j)``
    with weights ``(1, 0, 0)``, i.e. exactly itself."""
    import igl

    fine_vertices = np.asarray(fine_vertices, dtype=np.float64)
    coarse_vertices = np.ascontiguousarray(coarse_vertices, dtype=np.float64)
    coarse_faces = np.ascontiguousarray(coarse_faces, dtype=np.int64)
    _, face, closest = igl.point_mesh_squared_distance(fine_vertices, coarse_vertices, coarse_faces)
    corners = coarse_faces[np.asarray(face, dtype=np.int64)]
    weights = barycentric_weights(np.asarray(closest), coarse_vertices[corners])
    coarse_of = -np.ones(len(fine_vertices), dtype=np.int64)
    coarse_of[kept] = np.arange(len(kept))
    is_kept = coarse_of >= 0
    corners[is_kept] = coarse_of[is_kept, None]
    weights[is_kept] = (1.0, 0.0, 0.0)
    return corners, weights


# --------------------------------------------------------------------------- the hierarchy


@dataclass(eq=False)
class MeshHierarchy:
    """Meshes ``M_0 .. M_L`` and the sampling between consecutive levels (module docstring).

    Attributes:
        vertices: ``L + 1`` arrays ``(n_i, 3)`` (level 0: the template).
        faces: ``L + 1`` arrays ``(m_i, 3)``.
        kept: ``L`` arrays ``(n_{i+1},)``: level-``i`` index of every level-``i+1`` vertex (``D_i``).
        up_index, up_weight: ``L`` arrays ``(n_i, 3)``: coarse corners and weights of ``U_i``.
        factors: the decimation factors.
    """

    vertices: list[np.ndarray]
    faces: list[np.ndarray]
    kept: list[np.ndarray]
    up_index: list[np.ndarray]
    up_weight: list[np.ndarray]
    factors: tuple[float, ...]

    @property
    def n_levels(self) -> int:
        """``L``: the number of down-sampling steps."""
        return len(self.kept)

    @property
    def sizes(self) -> list[int]:
        """Vertex counts ``n_0 .. n_L``."""
        return [len(v) for v in self.vertices]

    def down_matrix(self, level: int) -> sp.csr_matrix:
        """``D_level`` (``n_{level+1} × n_level``): selects the kept vertices."""
        kept = self.kept[level]
        return sp.csr_matrix((np.ones(len(kept)), (np.arange(len(kept)), kept)),
                             shape=(len(kept), len(self.vertices[level])))

    def up_matrix(self, level: int) -> sp.csr_matrix:
        """``U_level`` (``n_level × n_{level+1}``): barycentric weights on the closest coarse face."""
        index, weight = self.up_index[level], self.up_weight[level]
        rows = np.repeat(np.arange(len(index)), 3)
        return sp.csr_matrix((weight.ravel(), (rows, index.ravel())),
                             shape=(len(index), len(self.vertices[level + 1])))

    def edges(self, level: int) -> np.ndarray:
        """Undirected edges ``(E, 2)`` of level ``level``."""
        return mesh_edges(self.faces[level])

    def to_arrays(self) -> dict[str, np.ndarray]:
        arrays = {"factors": np.asarray(self.factors, dtype=np.float64)}
        for level, (vertices, faces) in enumerate(zip(self.vertices, self.faces)):
            arrays[f"vertices_{level}"] = vertices
            arrays[f"faces_{level}"] = faces
        for level in range(self.n_levels):
            arrays[f"kept_{level}"] = self.kept[level]
            arrays[f"up_index_{level}"] = self.up_index[level]
            arrays[f"up_weight_{level}"] = self.up_weight[level]
        return arrays

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, Any]) -> "MeshHierarchy":
        def get(name, dtype):
            value = arrays[name]
            value = value.numpy() if torch.is_tensor(value) else np.asarray(value)
            return value.astype(dtype)

        factors = tuple(float(f) for f in get("factors", np.float64))
        levels = len(factors)
        return cls(
            vertices=[get(f"vertices_{i}", np.float64) for i in range(levels + 1)],
            faces=[get(f"faces_{i}", np.int64) for i in range(levels + 1)],
            kept=[get(f"kept_{i}", np.int64) for i in range(levels)],
            up_index=[get(f"up_index_{i}", np.int64) for i in range(levels)],
            up_weight=[get(f"up_weight_{i}", np.float64) for i in range(levels)],
            factors=factors,
        )


def _check_factors(factors: Sequence[float]) -> tuple[float, ...]:
    factors = tuple(float(f) for f in factors)
    if not factors:
        raise ValueError("downsampling_factors needs at least one level")
    if any(not f > 1.0 for f in factors):
        raise ValueError(f"downsampling factors must exceed 1, got {list(factors)}")
    return factors


def mesh_hierarchy(vertices: np.ndarray, faces: np.ndarray, factors: Sequence[float] = (4, 4, 4, 4),
                   cache: bool = True) -> MeshHierarchy:
    """The sampling hierarchy of a template mesh (module docstring), cached by content.

    Args:
        vertices: ``(n, 3)`` template positions (taken as float32, so the key does not depend on
            how the caller stored them).
        faces: ``(m, 3)`` faces.
        factors: decimation factor per level (``n_{i+1} = ceil(n_i / f_i)``).
        cache: load from / store to the disk cache.
    """
    factors = _check_factors(factors)
    vertices = np.asarray(vertices, dtype=np.float32)
    faces = np.asarray(faces, dtype=np.int64)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or faces.ndim != 2 or faces.shape[1] != 3:
        raise ValueError(f"mesh_hierarchy needs vertices (n, 3) and faces (m, 3), got {vertices.shape} and {faces.shape}")
    if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise MeshDataError(f"faces index vertices outside 0..{len(vertices) - 1}")

    def compute() -> dict[str, np.ndarray]:
        level_vertices = [vertices.astype(np.float64)]
        level_faces = [faces]
        kept_all, up_index, up_weight = [], [], []
        for level, factor in enumerate(factors):
            fine_vertices, fine_faces = level_vertices[-1], level_faces[-1]
            target = math.ceil(len(fine_vertices) / factor)
            try:
                kept, coarse_faces = decimate_to_vertex_count(fine_vertices, fine_faces, target)
            except ValueError as error:
                raise ValueError(f"level {level + 1} of the sampling hierarchy (factors {list(factors)}, sizes so far "
                                 f"{[len(v) for v in level_vertices]}): {error}") from None
            coarse_vertices = fine_vertices[kept]
            index, weight = upsampling_weights(fine_vertices, coarse_vertices, coarse_faces, kept)
            level_vertices.append(coarse_vertices)
            level_faces.append(coarse_faces)
            kept_all.append(kept)
            up_index.append(index)
            up_weight.append(weight)
        return MeshHierarchy(level_vertices, level_faces, kept_all, up_index, up_weight, factors).to_arrays()

    if cache:
        key = content_hash(vertices, faces, params={"factors": list(factors), "decimation": "igl.qslim",
                                                    "version": SAMPLING_CACHE_VERSION})
        arrays = NpzCache(cache_dir(), CACHE_NAMESPACE).get_or_compute(key, compute)
    else:
        arrays = compute()
    return MeshHierarchy.from_arrays(arrays)


# --------------------------------------------------------------------------- torch side


class Resampling(nn.Module):
    """A sparse matrix with ``k`` non-zeros per row — ``D_i`` (``k = 1``) or ``U_i`` (``k = 3``) —
    applied along dimension ``dim`` of the features as a weighted gather (the same product as
    ``torch.sparse.mm`` with the matrix, without building it per batch).

    Args:
        index: ``(n_out, k)`` input rows of every output row.
        weight: ``(n_out, k)`` their weights, or None (all ones, ``k = 1``: a selection).
        dim: the vertex dimension of the features (0: node-major ``(n, B, C)``; 1: ``(B, n, C)``).
    """

    def __init__(self, index: np.ndarray, weight: np.ndarray | None, dim: int):
        super().__init__()
        index = torch.as_tensor(np.asarray(index, dtype=np.int64)).reshape(len(index), -1)
        self.n_out, self.k = index.shape
        self.dim = int(dim)
        self.register_buffer("index", index.reshape(-1).contiguous(), persistent=False)
        if weight is None:
            if self.k != 1:
                raise ValueError("a selection (no weights) has one entry per row")
            self.weight = None
        else:
            weight = torch.as_tensor(np.asarray(weight, dtype=np.float32)).reshape(self.n_out, self.k)
            self.register_buffer("weight", weight, persistent=False)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        gathered = x.index_select(self.dim, self.index)
        if self.weight is None:
            return gathered
        shape = list(x.shape)
        shape[self.dim:self.dim + 1] = [self.n_out, self.k]
        gathered = gathered.reshape(shape)
        weight_shape = [1] * len(shape)
        weight_shape[self.dim], weight_shape[self.dim + 1] = self.n_out, self.k
        return (gathered * self.weight.to(x.dtype).reshape(weight_shape)).sum(dim=self.dim + 1)

    def extra_repr(self) -> str:
        return f"rows={self.n_out}, per_row={self.k}, dim={self.dim}"


class HierarchicalMeshAutoencoder(StandardizedMeshAutoencoder):
    """What the baselines on a fixed sampling hierarchy share (CoMA, Neural3DMM, MeshConv): one
    connectivity, a hierarchy of its template computed in :meth:`build_context` (where the
    network, whose size depends on the hierarchy, is created — so a fresh model has its
    parameters as soon as it knows its mesh, and a bundle's ``load_state_dict`` recreates them
    from the saved hierarchy before filling them), whole-mesh standardization (§8.1).
    Subclasses say how the hierarchy is computed and restored, create their layers in
    :meth:`build_network` and may keep more per-connectivity arrays (:meth:`context_arrays`).

    Args:
        n_vertices: ``n`` of the connectivity.
        latent_dim: the model's code size parameter (``hr``, or per kept vertex for MeshConv).
    """

    per_connectivity = True
    input_kind = "irregular"

    def __init__(self, n_vertices: int, latent_dim: int):
        super().__init__(latent_dim, n_vertices)
        self.hierarchy: Any = None
        self._restored: dict[str, Any] | None = None

    def compute_hierarchy(self, info: ConnectivityInfo) -> Any:  # pragma: no cover - abstract
        """The hierarchy of ``info``'s template (an object with ``to_arrays()``)."""
        raise NotImplementedError

    def restore_hierarchy(self, arrays: Mapping[str, Any], info: ConnectivityInfo) -> Any:  # pragma: no cover - abstract
        """The hierarchy saved in ``arrays``; raises ``ValueError`` when it does not fit ``info``."""
        raise NotImplementedError

    # ----------------------------------------------------------------- context

    def build_context(self, info: ConnectivityInfo) -> None:
        others = sorted(set(self.connectivities) - {info.key})
        if others:
            del self.connectivities[info.key]  # add_connectivity registered it before calling us
            raise ValueError(f"{type(self).__name__} handles one connectivity and already has {others}; "
                             f"build another model for {info.key!r}")
        restored, self._restored = self._restored, None
        if restored is not None and self._holds(restored):
            return  # loading this model's own state (e.g. resuming): keep the layers, and the optimizer's hold on them
        hierarchy = self.compute_hierarchy(info) if restored is None else self.restore_hierarchy(restored, info)
        self.hierarchy = hierarchy
        self.build_network(hierarchy, restored or {})

    def _holds(self, arrays: Mapping[str, Any]) -> bool:
        """The model already has exactly this context (hierarchy and subclass arrays) and its network."""
        if self.hierarchy is None or getattr(self, "network", None) is None:
            return False
        current = {**self.hierarchy.to_arrays(), **self.context_arrays()}
        if set(current) != set(arrays):
            return False
        for name, value in arrays.items():
            value = value.numpy() if torch.is_tensor(value) else np.asarray(value)
            if value.shape != current[name].shape or not np.array_equal(value, current[name]):
                return False
        return True

    def build_network(self, hierarchy: Any, restored: Mapping[str, Any]) -> None:  # pragma: no cover - abstract
        """Create the layers for ``hierarchy`` (as submodules, so that loading finds them);
        ``restored`` holds what :meth:`context_arrays` saved, when loading."""
        raise NotImplementedError

    def context_arrays(self) -> dict[str, np.ndarray]:
        """Per-connectivity arrays saved with the model besides the hierarchy (subclasses)."""
        return {}

    def get_extra_state(self) -> dict[str, Any]:
        state = super().get_extra_state()
        if self.hierarchy is not None:
            arrays = {**self.hierarchy.to_arrays(), **self.context_arrays()}
            state["context"] = {name: torch.as_tensor(np.ascontiguousarray(value)) for name, value in arrays.items()}
        return state

    def set_extra_state(self, state: Mapping[str, Any]) -> None:
        self._restored = dict(state["context"]) if state.get("context") is not None else None
        try:
            super().set_extra_state(state)
        finally:
            self._restored = None

    def _require_context(self) -> Any:
        if self.hierarchy is None:
            raise RuntimeError(f"{type(self).__name__} has no mesh yet: call add_connectivity(ConnectivityInfo(...)) "
                               "with the template of its connectivity first")
        return self.hierarchy

    # ----------------------------------------------------------------- the autoencoder

    def encode(self, inputs: torch.Tensor, key: str | None = None) -> torch.Tensor:
        self._require_context()
        return self.network.encode(inputs)

    def decode(self, latent: torch.Tensor, key: str | None = None) -> torch.Tensor:
        self._require_context()
        return self.network.decode(latent)


class SampledMeshAutoencoder(HierarchicalMeshAutoencoder):
    """CoMA's and Neural3DMM's base: the QEM sampling hierarchy of the template (module docstring).

    Args:
        n_vertices: ``n`` of the connectivity.
        latent_dim: ``hr``.
        downsampling_factors: decimation factor per level (CoMA / Neural3DMM: ``[4, 4, 4, 4]``).
    """

    def __init__(self, n_vertices: int, latent_dim: int, downsampling_factors: Sequence[float] = (4, 4, 4, 4)):
        super().__init__(n_vertices, latent_dim)
        self.downsampling_factors = _check_factors(downsampling_factors)

    def compute_hierarchy(self, info: ConnectivityInfo) -> MeshHierarchy:
        return mesh_hierarchy(info.template, info.faces, self.downsampling_factors)

    def restore_hierarchy(self, arrays: Mapping[str, Any], info: ConnectivityInfo) -> MeshHierarchy:
        hierarchy = MeshHierarchy.from_arrays(arrays)
        if hierarchy.sizes[0] != info.n_vertices or hierarchy.factors != self.downsampling_factors:
            raise ValueError(f"the saved sampling hierarchy (sizes {hierarchy.sizes}, factors {list(hierarchy.factors)}) "
                             f"does not fit {info.key!r} ({info.n_vertices} vertices, factors "
                             f"{list(self.downsampling_factors)})")
        return hierarchy
