"""The lattice of a semi-regular patch: padded node sets, rotations, pooling maps, hex arrays (§5.2.1).

A patch of refinement level ``rl`` is a triangle of the regular triangular lattice with
``N = 2**rl`` intervals per side. Lattice point ``(i, j)`` lies at ``c0 + i (c1 - c0) / N +
j (c2 - c0) / N`` (the convention of :mod:`meshae.remesh.subdivide`); its six neighbours are
``(i ± 1, j)``, ``(i, j ± 1)``, ``(i + 1, j - 1)`` and ``(i - 1, j + 1)`` (:data:`HEX_DIRECTIONS`,
counter-clockwise). Distances on this lattice: the *hex distance* ``max(|di|, |dj|, |di + dj|)``
(number of edges) and the Euclidean one, ``|d|**2 = di**2 + di dj + dj**2`` in edge lengths.

:class:`PatchGrid` is one level of CoSMA's patch hierarchy: the *full triangle*
``i >= -PS, j >= -PS, i + j <= N + PS`` of side ``N + 3 PS`` around the patch (276 nodes at
``rl = 4, PS = 2``). Inside it

* the **patch** is the ``P = (N + 1)(N + 2) / 2`` points with ``i, j >= 0, i + j <= N`` (153 at
  ``rl = 4``), listed by :attr:`PatchGrid.patch_nodes` in the row-major order of the SR patch
  table;
* the **padded patch** ``Pad_PS`` is the points within hex distance ``PS`` of the patch — the
  patch and its ``PS``-ring (267 at ``rl = 4, PS = 2``; Table 5.1's input size), what
  Algorithm 2 fills from the mesh (:mod:`meshae.patches.padding`);
* the remaining ``9`` nodes (three at each corner, hex distance ``> PS``) only complete the
  triangle: they copy their nearest padded nodes.

Why the full triangle: pooling keeps the even lattice points (eq. 5.6), and the even points of
the 267-node padded patch are not a triangle (three corners are missing), whereas Table 5.1's
pooled sizes 78 and 15 are exactly the triangles of side ``N/2 + 3`` (level 3 with a 1-ring)
and ``N/4`` (level 2, no padding). The authors' spectral code (``Fraunhofer-SCAI/spectral_cosma``,
``cosma/globals.py``) does the same: its level-4 graph is the 276-node triangle whose 9
corner nodes repeat values of neighbouring padded vertices. :func:`patch_hierarchy` chains the
levels ``(rl, PS) → (rl - 1, PS // 2) → (rl - 2, PS // 4)``: 276 → 78 → 15.

Between levels (fine ``l`` → coarse ``l + 1``, coarse node ``(a, b)`` = fine node ``(2a, 2b)``):

* :func:`pooling_map` — eq. (5.6): the average of the kept vertex and its six neighbours. At
  the rim of the node set, where a neighbour is missing, the pair of opposite neighbours is
  dropped together, so the pooled value of a linear field is still its value at the kept vertex.
  (The authors average the neighbours present.)
* :func:`unpooling_map` — one midpoint subdivision: kept vertices copy, new vertices average
  the two coarse vertices of the edge they split. Fine nodes outside the coarse node set (the
  1-ring of level 3, unpooled from the unpadded level 2) copy their nearest defined fine nodes,
  as the authors' unpooler sets "boundary vertices identical to inner vertices".

The three rotations of a patch (0°, 120°, 240°, §8.1's augmentation) are index permutations
of every node set (:meth:`PatchGrid.rotation`): the rotated patch with corners ``(c1, c2, c0)``
has at ``(i', j')`` the value of ``(N - i' - j', i')``.

For hexagonal convolutions in hexagdly's layout (rectangular arrays whose odd columns sit half
a cell lower), :meth:`PatchGrid.hex_array` places the nodes at ``col = j + PS`` and
``row = R0 - i - (col + 1) // 2``: 23×23 / 12×12 / 5×5 arrays for the three levels.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property, lru_cache

import numpy as np

from meshae.remesh.subdivide import grid_points

__all__ = [
    "HEX_DIRECTIONS",
    "PatchGrid",
    "LinearMap",
    "PatchHierarchy",
    "patch_grid",
    "patch_hierarchy",
    "pooling_map",
    "unpooling_map",
    "hex_norm",
    "lattice_sq_distance",
    "ring_position",
]

HEX_DIRECTIONS = np.array([(1, 0), (0, 1), (-1, 1), (-1, 0), (0, -1), (1, -1)], dtype=np.int64)
"""The six lattice neighbours of ``(0, 0)``, counter-clockwise from ``+i`` (toward ``c1``)."""


def hex_norm(di, dj):
    """Hex (graph) distance of lattice offsets: ``max(|di|, |dj|, |di + dj|)``."""
    di, dj = np.asarray(di), np.asarray(dj)
    return np.maximum(np.maximum(np.abs(di), np.abs(dj)), np.abs(di + dj))


def lattice_sq_distance(di, dj):
    """Squared Euclidean length of lattice offsets in edge lengths: ``di² + di dj + dj²`` (exact integers)."""
    di, dj = np.asarray(di), np.asarray(dj)
    return di * di + di * dj + dj * dj


def ring_position(a, b) -> tuple[np.ndarray, np.ndarray]:
    """Ring radius ``r`` (hex distance from the origin) and counter-clockwise position
    ``u ∈ [0, 6r)`` on that ring of local lattice coordinates ``(a, b)``.

    ``u = 0`` is ``(r, 0)``, ``u = r`` is ``(0, r)``, ``u = 2r`` is ``(-r, r)``, ``u = 3r`` is
    ``(-r, 0)``, ``u = 4r`` is ``(0, -r)``, ``u = 5r`` is ``(r, -r)``; sector ``k = u // r`` is
    the 60° wedge between directions ``k`` and ``k + 1`` of :data:`HEX_DIRECTIONS`. The origin
    has ``r = u = 0``.
    """
    a, b = np.asarray(a, dtype=np.int64), np.asarray(b, dtype=np.int64)
    r = hex_norm(a, b)
    s = a + b
    u = np.select(
        [(a > 0) & (b >= 0), (a <= 0) & (s > 0), (b > 0) & (s <= 0), (a < 0) & (b <= 0), (a >= 0) & (b < 0) & (s < 0)],
        [b, r - a, 3 * r - b, 3 * r - b, 4 * r + a],
        default=5 * r + s,
    )
    return r, np.where(r == 0, 0, u)


@dataclass(frozen=True, eq=False)
class PatchGrid:
    """One level of the padded patch lattice (see the module docstring).

    Attributes:
        level: refinement level ``rl`` of the patch (``N = 2**rl``).
        padding: padding size ``PS`` (rings around the patch).
        coords: ``(n, 2)`` lattice coordinates ``(i, j)`` of the nodes of the full triangle,
            row-major (``i`` ascending, then ``j``).
    """

    level: int
    padding: int
    coords: np.ndarray = field(repr=False)

    @property
    def side(self) -> int:
        """``N = 2**level`` intervals along a patch side."""
        return 2**self.level

    @property
    def n_nodes(self) -> int:
        """Nodes of the full triangle (276 at ``rl = 4, PS = 2``)."""
        return int(self.coords.shape[0])

    @cached_property
    def _lookup(self) -> np.ndarray:
        extent = self.side + 3 * self.padding + 1
        table = np.full((extent, extent), -1, dtype=np.int64)
        table[self.coords[:, 0] + self.padding, self.coords[:, 1] + self.padding] = np.arange(self.n_nodes)
        return table

    def node_of(self, i, j) -> np.ndarray | int:
        """Node index of lattice points ``(i, j)`` (an int for scalars); ``-1`` where the point is not in the grid."""
        i, j = np.broadcast_arrays(np.asarray(i, dtype=np.int64), np.asarray(j, dtype=np.int64))
        ii, jj = (i + self.padding).ravel(), (j + self.padding).ravel()
        extent = self._lookup.shape[0]
        inside = (ii >= 0) & (jj >= 0) & (ii < extent) & (jj < extent)
        out = np.full(ii.shape, -1, dtype=np.int64)
        out[inside] = self._lookup[ii[inside], jj[inside]]
        return int(out[0]) if i.ndim == 0 else out.reshape(i.shape)

    @cached_property
    def in_patch(self) -> np.ndarray:
        """``(n,)`` the node lies in the patch itself (``P`` nodes)."""
        i, j = self.coords.T
        return (i >= 0) & (j >= 0) & (i + j <= self.side)

    @cached_property
    def patch_distance(self) -> np.ndarray:
        """``(n,)`` hex distance of every node from the patch (0 inside)."""
        i, j = self.coords.T
        n = self.side
        # hex distance to the triangle {i >= 0, j >= 0, i + j <= n}: the largest violation of
        # the three half-planes and of the three "corner" constraints of the hexagonal metric
        return np.maximum.reduce([np.zeros_like(i), -i, -j, i + j - n, -(i + j), i - n, j - n])

    @cached_property
    def in_padded(self) -> np.ndarray:
        """``(n,)`` the node lies in the padded patch (hex distance ``<= PS`` from the patch)."""
        return self.patch_distance <= self.padding

    @property
    def n_padded(self) -> int:
        """Nodes of the padded patch ``Pad_PS`` (267 at ``rl = 4, PS = 2``)."""
        return int(self.in_padded.sum())

    @property
    def patch_size(self) -> int:
        n = self.side
        return (n + 1) * (n + 2) // 2

    @cached_property
    def patch_nodes(self) -> np.ndarray:
        """``(P,)`` node of every patch grid point, in the SR patch-table order (row-major ``i``, ``j``)."""
        ij = grid_points(self.side)
        return self.node_of(ij[:, 0], ij[:, 1])

    @cached_property
    def padded_nodes(self) -> np.ndarray:
        """``(n_padded,)`` the nodes of the padded patch, ascending."""
        return np.flatnonzero(self.in_padded)

    @cached_property
    def neighbours(self) -> np.ndarray:
        """``(n, 6)`` node of every lattice neighbour (order of :data:`HEX_DIRECTIONS`), ``-1`` outside."""
        i, j = self.coords.T
        return self.node_of(i[:, None] + HEX_DIRECTIONS[:, 0], j[:, None] + HEX_DIRECTIONS[:, 1])

    @cached_property
    def edges(self) -> np.ndarray:
        """``(E, 2)`` undirected lattice edges between nodes (each once, ``a < b``)."""
        a = np.repeat(np.arange(self.n_nodes), 6)
        b = self.neighbours.reshape(-1)
        keep = b > a
        return np.stack([a[keep], b[keep]], axis=1)

    def rotation(self, turns: int) -> np.ndarray:
        """``(n,)`` node permutation of a rotation by ``turns × 120°``: the rotated patch (corners
        ``(c1, c2, c0)`` for one turn) has at node ``k`` the value of node ``perm[k]``."""
        turns = int(turns) % 3
        perm = np.arange(self.n_nodes)
        i, j = self.coords.T
        once = self.node_of(self.side - i - j, i)
        if (once < 0).any():  # pragma: no cover - the full triangle is rotation invariant
            raise AssertionError("patch grid is not invariant under the 120° rotation")
        for _ in range(turns):
            perm = perm[once]
        return perm

    def patch_rotation(self, turns: int) -> np.ndarray:
        """``(P,)`` the rotation on the patch grid points in SR order (``patch[perm]`` is the rotated patch)."""
        node_to_patch = np.full(self.n_nodes, -1, dtype=np.int64)
        node_to_patch[self.patch_nodes] = np.arange(self.patch_size)
        return node_to_patch[self.rotation(turns)[self.patch_nodes]]

    def hex_array(self) -> tuple[np.ndarray, np.ndarray, tuple[int, int]]:
        """``(rows, cols, (H, W))``: where every node sits in a hexagdly array.

        hexagdly's arrays have odd columns shifted down by half a cell, so a cell in an even
        column has its neighbours of the adjacent columns in rows ``r - 1`` and ``r``, a cell in
        an odd column in rows ``r`` and ``r + 1``. With ``col = j - min(j)`` and
        ``row = R0 - i - (col + 1) // 2`` the lattice neighbours of :data:`HEX_DIRECTIONS` are
        exactly those cells, whatever the parity of the offset.
        """
        i, j = self.coords.T
        cols = j - j.min()
        rows = -i - (cols + 1) // 2
        rows = rows - rows.min()
        return rows, cols, (int(rows.max()) + 1, int(cols.max()) + 1)


@lru_cache(maxsize=None)
def patch_grid(level: int, padding: int = 0) -> PatchGrid:
    """The (cached) full-triangle node set of level ``level`` padded by ``padding`` rings."""
    if level < 0 or padding < 0:
        raise ValueError(f"patch_grid: level and padding must be non-negative, got {level}, {padding}")
    side = 2**level + 3 * padding
    ij = grid_points(side) - padding
    return PatchGrid(level=int(level), padding=int(padding), coords=ij.astype(np.int64))


@dataclass(frozen=True, eq=False)
class LinearMap:
    """A fixed linear map between node sets as index and weight tables: ``out[k] = Σ_t weight[k, t] · x[index[k, t]]``.

    Attributes:
        index: ``(n_out, T)`` source nodes (padded with 0 where the weight is 0).
        weight: ``(n_out, T)`` weights.
        n_in: number of source nodes.
    """

    index: np.ndarray
    weight: np.ndarray
    n_in: int

    @property
    def n_out(self) -> int:
        return int(self.index.shape[0])

    def dense(self) -> np.ndarray:
        """``(n_out, n_in)`` matrix of the map."""
        matrix = np.zeros((self.n_out, self.n_in))
        np.add.at(matrix, (np.repeat(np.arange(self.n_out), self.index.shape[1]), self.index.reshape(-1)),
                  self.weight.reshape(-1))
        return matrix

    def __call__(self, values: np.ndarray) -> np.ndarray:
        """Apply to ``(..., n_in)`` values (numpy)."""
        return (values[..., self.index] * self.weight).sum(axis=-1)


def _pack(rows: list[dict[int, float]], n_in: int) -> LinearMap:
    width = max(1, max(len(row) for row in rows))
    index = np.zeros((len(rows), width), dtype=np.int64)
    weight = np.zeros((len(rows), width))
    for k, row in enumerate(rows):
        index[k, : len(row)] = list(row.keys())
        weight[k, : len(row)] = list(row.values())
    return LinearMap(index, weight, n_in)


def _coarse_fine(fine: PatchGrid, coarse: PatchGrid) -> np.ndarray:
    if coarse.level != fine.level - 1:
        raise ValueError(f"levels {fine.level} -> {coarse.level}: pooling undoes one subdivision")
    kept = fine.node_of(2 * coarse.coords[:, 0], 2 * coarse.coords[:, 1])
    if (kept < 0).any():
        raise ValueError(f"grid (rl={coarse.level}, PS={coarse.padding}) is not a subset of the even nodes of "
                         f"(rl={fine.level}, PS={fine.padding})")
    return kept


def pooling_map(fine: PatchGrid, coarse: PatchGrid) -> LinearMap:
    """Eq. (5.6): every coarse node is the mean of its fine node and that node's six neighbours;
    where a neighbour is missing (rim of the node set), it and the opposite neighbour are left out."""
    kept = _coarse_fine(fine, coarse)
    neighbours = fine.neighbours[kept]  # (n_coarse, 6)
    rows = []
    for centre, ring in zip(kept, neighbours):
        members = [int(centre)]
        for d in range(3):  # opposite directions d and d + 3
            if ring[d] >= 0 and ring[d + 3] >= 0:
                members += [int(ring[d]), int(ring[d + 3])]
        rows.append({m: 1.0 / len(members) for m in members})
    return _pack(rows, fine.n_nodes)


def _nearest(candidates: np.ndarray, coords: np.ndarray, targets: np.ndarray) -> list[np.ndarray]:
    """For every target node, the candidate nodes at the smallest Euclidean lattice distance."""
    d = lattice_sq_distance(coords[targets, None, 0] - coords[None, candidates, 0],
                            coords[targets, None, 1] - coords[None, candidates, 1])
    best = d.min(axis=1, keepdims=True)
    return [candidates[row] for row in (d == best)]


def unpooling_map(coarse: PatchGrid, fine: PatchGrid) -> LinearMap:
    """One midpoint subdivision (Fig. 2.2): kept nodes copy, new nodes average the two coarse
    nodes of the edge they split; fine nodes outside the coarse support copy (the mean of)
    their nearest defined fine nodes."""
    kept = _coarse_fine(fine, coarse)
    coarse_of = np.full(fine.n_nodes, -1, dtype=np.int64)
    coarse_of[kept] = np.arange(coarse.n_nodes)
    i, j = fine.coords.T
    di, dj = i % 2, j % 2
    diagonal = (di == 1) & (dj == 1)
    dj_signed = np.where(diagonal, -1, dj)
    a = coarse.node_of((i - di) // 2, (j - dj_signed) // 2)
    b = coarse.node_of((i + di) // 2, (j + dj_signed) // 2)
    rows: list[dict[int, float] | None] = []
    for k in range(fine.n_nodes):
        if a[k] < 0 or b[k] < 0:
            rows.append(None)
        elif a[k] == b[k]:
            rows.append({int(a[k]): 1.0})
        else:
            rows.append({int(a[k]): 0.5, int(b[k]): 0.5})
    defined = np.array([row is not None for row in rows])
    missing = np.flatnonzero(~defined)
    if missing.size:
        for target, sources in zip(missing, _nearest(np.flatnonzero(defined), fine.coords, missing)):
            row: dict[int, float] = {}
            for source in sources:
                for node, w in rows[source].items():
                    row[node] = row.get(node, 0.0) + w / len(sources)
            rows[target] = row
    return _pack(rows, coarse.n_nodes)


@dataclass(frozen=True, eq=False)
class PatchHierarchy:
    """CoSMA's patch levels and the maps between them (Fig. 5.4).

    Attributes:
        grids: ``grids[0]`` the padded input level, ``grids[l]`` after ``l`` poolings.
        pooling: ``pooling[l]`` maps level ``l`` to ``l + 1`` (eq. 5.6).
        unpooling: ``unpooling[l]`` maps level ``l + 1`` back to ``l`` (midpoint subdivision).
    """

    grids: tuple[PatchGrid, ...]
    pooling: tuple[LinearMap, ...]
    unpooling: tuple[LinearMap, ...]

    @property
    def sizes(self) -> tuple[int, ...]:
        return tuple(grid.n_nodes for grid in self.grids)


@lru_cache(maxsize=None)
def patch_hierarchy(level: int = 4, padding: int = 2, depth: int = 2) -> PatchHierarchy:
    """Levels ``(rl, PS), (rl - 1, PS // 2), ...`` (``depth`` poolings): 276 → 78 → 15 at ``rl = 4, PS = 2``."""
    if depth > level:
        raise ValueError(f"patch_hierarchy: {depth} poolings need refinement level >= {depth}, got {level}")
    grids = tuple(patch_grid(level - l, padding >> l) for l in range(depth + 1))
    pooling = tuple(pooling_map(grids[l], grids[l + 1]) for l in range(depth))
    unpooling = tuple(unpooling_map(grids[l + 1], grids[l]) for l in range(depth))
    return PatchHierarchy(grids, pooling, unpooling)
