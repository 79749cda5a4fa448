"""Padding of semi-regular patches (Algorithm 2, §5.2.1) as fixed index and weight tables.

CoSMA feeds every patch with a padding of ``PS`` rings taken from the neighbouring patches, so
that the convolutions see the patch in its context. Away from the base vertices every vertex of
an SR mesh has degree 6, so the padding is the regular ``PS``-ring of the patch; at the patch
corners (base vertices of any degree) and at the boundary of the shape it must be approximated.
The padded values are a fixed linear combination of mesh vertices, so the padding of a whole
connectivity is computed once, as tables ``index (nb, n_nodes, K)`` and ``weight (nb, n_nodes, K)``
(:class:`PatchPadding`), and applied to any frame — or batch of frames — by one gather
(:func:`pad_patches`). Weights of every node sum to one, so the padding commutes with
translations (patch centring, §8.4) and reproduces any affine field on a regular neighbourhood.

How each node of the padded grid (:class:`meshae.patches.grid.PatchGrid`) is filled, for
patch ``p`` with corners ``c0, c1, c2``:

* **Sides.** A node across a side of ``p`` lies in the triangle of the neighbouring patch ``q``
  across that base edge; its vertex is read from ``q``'s patch table (the lattices of ``p``
  and ``q`` continue each other: degree 6 along base edges). ``q``'s orientation does not
  matter: the correspondence is found through the shared side's vertices.
* **Corners.** Around a corner ``c`` of degree ``d`` (``d`` patches in a closed fan), the
  lattice has six 60° sectors: ``p``, the two side neighbours and three more, whereas the mesh
  has ``d - 3`` more patches. A node at ring ``r`` around ``c`` and angular position ``t ∈ (0, 3r)``
  past the counter-clockwise side neighbour is mapped to the mesh ring of radius ``r`` around
  ``c`` (``r + 1`` grid points per patch, read from each patch's table):

  - ``d = 6``: one to one — the true ``PS``-ring (Algorithm 2, "regular degree");
  - ``d < 6``: the ``3r`` lattice steps are stretched over the ``(d - 3) r`` mesh steps and the
    value is interpolated linearly between the two nearest ring vertices ("interpolate");
  - ``d > 6``: the first half of the steps takes the ring vertices counter-clockwise from one
    side neighbour, the second half clockwise from the other ("the closest vertices in both
    cyclic rotations"); the vertices in the middle of the fan are skipped.

* **Shape boundary.** Where the fan or a side ends at the boundary of the shape (or at a
  non-manifold base edge, which is treated as a boundary) there is nothing to read: such a node
  repeats the boundary — it takes the (mean of the) nearest filled node(s) of ``p``'s grid in the
  Euclidean lattice metric. Across a straight boundary side this is the boundary vertex at the
  foot of the perpendicular: nodes two rows out copy a boundary vertex, nodes one row out (which
  sit between two boundary vertices) take their mean. At a boundary corner the fan's patches
  are used as far as they reach from both sides, the rest repeats the nearest filled nodes.
* **Completion.** The 9 nodes of the full triangle beyond the padded patch (see
  :mod:`meshae.patches.grid`) copy their nearest padded nodes.

Where this differs from the authors' code (``Fraunhofer-SCAI/conv_sr_mesh_autoencoder``,
``mesh/subdivided_mesh.py``): they fill the padding ring by ring, each cell with the unmatched
common neighbour of two already placed neighbouring cells, which gives the same regular ring;
cells left empty (low-degree corners, boundary) are set to the mean of their filled neighbours
in the hexagonal array. The interpolation and the boundary rule above are fixed, explicit
functions of the fan instead, so that the padding of a patch rotated by 120° is exactly the
rotated padding (tested), which the rotation augmentation relies on.
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import torch

from meshae.patches.grid import PatchGrid, _nearest, patch_grid, ring_position
from meshae.remesh.subdivide import grid_index, patch_side_indices

__all__ = ["PatchPadding", "patch_padding", "pad_patches", "padding_tensors"]

# corner slots of a patch: grid position, the two sides at the corner (the one along the local
# e_i direction, then the one along e_j, counter-clockwise), and their unit grid directions
_SLOT_SIDES = ((0, 2), (1, 0), (2, 1))
_SLOT_DIRS = (((1, 0), (0, 1)), ((-1, 1), (-1, 0)), ((0, -1), (1, -1)))
_MAX_FAN = 64


def _corner_positions(n: int) -> np.ndarray:
    return np.array([(0, 0), (n, 0), (0, n)], dtype=np.int64)


def _local_coords(slot: int, i: np.ndarray, j: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Lattice coordinates in the frame of corner ``slot``: the corner at the origin, ``e_i``
    toward the next corner counter-clockwise, ``e_j`` toward the previous one."""
    if slot == 0:
        return i, j
    if slot == 1:
        return j, n - i - j
    return n - i - j, i


@dataclass(frozen=True)
class _Template:
    """Per-grid constants: for every node outside the patch but inside the padded patch, the
    corner whose fan fills it and its ring radius / position in that corner's local frame."""

    corner: np.ndarray  # (n,) slot 0/1/2, -1 for patch nodes and nodes beyond the padding
    radius: np.ndarray  # (n,)
    position: np.ndarray  # (n,)
    completion: tuple[tuple[int, tuple[int, ...]], ...]  # (node, nearest padded nodes) beyond the padding


@lru_cache(maxsize=None)
def _template(level: int, padding: int) -> _Template:
    grid = patch_grid(level, padding)
    n = grid.side
    i, j = grid.coords.T
    outside = grid.in_padded & ~grid.in_patch
    corner = np.full(grid.n_nodes, -1, dtype=np.int64)
    side0 = (j < 0) & (i + j >= 0) & (i <= n)
    side1 = (i + j > n) & (i <= n) & (j <= n)
    side2 = (i < 0) & (j <= n) & (i + j >= 0)
    corner[outside & side0] = 0
    corner[outside & side1 & (corner < 0)] = 1
    corner[outside & side2 & (corner < 0)] = 2
    rest = outside & (corner < 0)
    corner[rest & (i + j < 0)] = 0
    corner[rest & (corner < 0) & (i > n)] = 1
    corner[rest & (corner < 0) & (j > n)] = 2
    assert not (outside & (corner < 0)).any()
    radius = np.zeros(grid.n_nodes, dtype=np.int64)
    position = np.zeros(grid.n_nodes, dtype=np.int64)
    for slot in range(3):
        mask = corner == slot
        a, b = _local_coords(slot, i[mask], j[mask], n)
        radius[mask], position[mask] = ring_position(a, b)
    extra = np.flatnonzero(~grid.in_padded)
    completion = tuple((int(node), tuple(int(s) for s in sources))
                       for node, sources in zip(extra, _nearest(grid.padded_nodes, grid.coords, extra)))
    return _Template(corner, radius, position, completion)


@dataclass
class _Fan:
    """The patches around one corner ``c`` of a patch, counter-clockwise from the patch (sector 0).

    ``sectors[m]`` (``m`` from ``-b`` to ``a``, or ``0 .. d - 1`` for a closed fan) is
    ``(patch, corner grid position, cw direction, ccw direction)``: the grid point at ring ``r``,
    offset ``o ∈ [0, r]`` from the clockwise side of sector ``m`` is
    ``corner + (r - o) cw + o ccw`` in that patch's grid.
    """

    sectors: dict
    closed: bool
    ccw: int  # a: sectors beyond the patch counter-clockwise (open fans)
    cw: int  # b: sectors beyond the patch clockwise (open fans)

    @property
    def degree(self) -> int:
        return len(self.sectors) if self.closed else self.ccw + self.cw + 1


class _Topology:
    """Patch adjacency across base edges (sides keyed by their end corners and midpoint vertex)."""

    def __init__(self, table: np.ndarray, n: int):
        self.table = table
        self.n = n
        sides = table[:, patch_side_indices(n)]  # (nb, 3, n + 1)
        ends = np.sort(sides[:, :, [0, -1]], axis=2)
        middle = sides[:, :, n // 2] if n >= 2 else np.full(sides.shape[:2], -1)
        keys = np.concatenate([ends, middle[:, :, None]], axis=2).reshape(-1, 3)
        _, group, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
        order = np.argsort(group.reshape(-1), kind="stable")
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
        pairs = np.flatnonzero(counts == 2)  # sides shared by exactly two patches (manifold base edges)
        first, second = order[starts[pairs]], order[starts[pairs] + 1]
        self.neighbour = np.full(len(keys), -1, dtype=np.int64)  # flat (patch * 3 + side) -> flat of the other
        self.neighbour[first], self.neighbour[second] = second, first
        self.boundary = (self.neighbour < 0).reshape(-1, 3)
        self.corners = table[:, [grid_index(0, 0, n), grid_index(n, 0, n), grid_index(0, n, n)]]

    def across(self, patch: int, side: int) -> tuple[int, int] | None:
        other = self.neighbour[3 * patch + side]
        return None if other < 0 else (int(other) // 3, int(other) % 3)

    def fan(self, patch: int, slot: int) -> _Fan:
        n = self.n
        positions = _corner_positions(n)
        vertex = self.corners[patch, slot]
        side_i, side_j = _SLOT_SIDES[slot]
        dir_i, dir_j = _SLOT_DIRS[slot]
        sectors = {0: (patch, positions[slot], np.array(dir_i), np.array(dir_j))}
        seen = {patch}

        def step(current: int, exit_side: int, counter_clockwise: bool):
            nxt = self.across(current, exit_side)
            if nxt is None:
                return None
            q, shared = nxt
            slots = np.flatnonzero(self.corners[q] == vertex)
            if len(slots) != 1:
                return None
            q_slot = int(slots[0])
            q_i, q_j = _SLOT_SIDES[q_slot]
            d_i, d_j = (np.array(d) for d in _SLOT_DIRS[q_slot])
            if shared not in (q_i, q_j):
                return None
            other_side, shared_dir, other_dir = (q_j, d_i, d_j) if shared == q_i else (q_i, d_j, d_i)
            if counter_clockwise:  # entered through its clockwise side
                return q, (q, positions[q_slot], shared_dir, other_dir), other_side, shared
            return q, (q, positions[q_slot], other_dir, shared_dir), other_side, shared

        def walk(exit_side: int, counter_clockwise: bool) -> tuple[list, bool]:
            """Sectors met walking around the vertex from ``patch``; True when the fan closed."""
            found_sectors, current = [], patch
            for _ in range(_MAX_FAN):
                found = step(current, exit_side, counter_clockwise)
                if found is None:
                    break
                q, sector, exit_next, shared = found
                if q == patch:
                    return found_sectors, counter_clockwise and shared == side_i
                if q in seen:
                    break
                found_sectors.append(sector)
                seen.add(q)
                current, exit_side = q, exit_next
            return found_sectors, False

        ccw_sectors, closed = walk(side_j, True)
        sectors.update({k: sector for k, sector in enumerate(ccw_sectors, start=1)})
        if closed:
            return _Fan(sectors, True, len(ccw_sectors), len(ccw_sectors))
        cw_sectors, _ = walk(side_i, False)
        sectors.update({-k: sector for k, sector in enumerate(cw_sectors, start=1)})
        return _Fan(sectors, False, len(ccw_sectors), len(cw_sectors))


def _mesh_position(r: int, u: int, fan: _Fan) -> int | None:
    """Three times the mesh ring position ``μ`` of lattice ring position ``u`` (``None``: beyond the shape)."""
    closed = fan.closed and fan.degree >= 3
    if r < u <= 2 * r:  # counter-clockwise side neighbour
        return 3 * u if (closed or fan.ccw >= 1) else None
    if u >= 5 * r:  # clockwise side neighbour
        return 3 * (u - 6 * r) if (closed or fan.cw >= 1) else None
    t = u - 2 * r  # corner region, 0 < t < 3r
    if closed:
        d = fan.degree
        if d == 6:
            return 3 * (2 * r + t)
        if d < 6:
            return 6 * r + t * (d - 3)
        return 3 * (2 * r + t) if 2 * t <= 3 * r else 3 * (-r - (3 * r - t))
    ccw_ok = t <= (fan.ccw - 1) * r
    cw_ok = (3 * r - t) <= (fan.cw - 1) * r
    if ccw_ok and (not cw_ok or 2 * t <= 3 * r):
        return 3 * (2 * r + t)
    if cw_ok:
        return 3 * (-r - (3 * r - t))
    return None


def _ring_vertex(mu: int, r: int, fan: _Fan, table: np.ndarray, n: int) -> int:
    if fan.closed:
        mu %= fan.degree * r
    m, o = divmod(mu, r)
    if m not in fan.sectors:  # the last ray of an open fan
        m, o = m - 1, r
    patch, corner, cw, ccw = fan.sectors[m]
    i, j = corner + (r - o) * cw + o * ccw
    return int(table[patch, grid_index(int(i), int(j), n)])


@dataclass(frozen=True, eq=False)
class PatchPadding:
    """Padded patch tables of one SR connectivity (Algorithm 2).

    Attributes:
        grid: the node set (full triangle; :attr:`PatchGrid.in_padded` marks ``Pad_PS``).
        index: ``(nb, n_nodes, K)`` mesh vertices of every node of every patch.
        weight: ``(nb, n_nodes, K)`` their weights (rows sum to one; unused slots weigh 0).
        boundary: ``(nb, 3)`` sides ``c0c1, c1c2, c2c0`` on the shape boundary (or a
            non-manifold base edge).
        corner_degree: ``(nb, 3)`` number of patches around each corner.
        corner_closed: ``(nb, 3)`` the fan around the corner is closed (interior base vertex).
    """

    grid: PatchGrid
    index: np.ndarray
    weight: np.ndarray
    boundary: np.ndarray
    corner_degree: np.ndarray
    corner_closed: np.ndarray

    @property
    def n_patches(self) -> int:
        return int(self.index.shape[0])

    def apply(self, vertices: np.ndarray) -> np.ndarray:
        """``(..., n, d)`` vertex values → ``(..., nb, n_nodes, d)`` padded patches (numpy)."""
        gathered = np.asarray(vertices)[..., self.index, :]  # (..., nb, n_nodes, K, d)
        return (gathered * self.weight[..., None]).sum(axis=-2)


def _build(table: np.ndarray, level: int, padding: int) -> PatchPadding:
    grid = patch_grid(level, padding)
    n = grid.side
    if padding > n:
        raise ValueError(f"padding size {padding} exceeds the {n} intervals of a level-{level} patch")
    template = _template(level, padding)
    topology = _Topology(table, n)
    nb = len(table)
    rows_all: list[list[dict[int, float] | None]] = []
    degree = np.zeros((nb, 3), dtype=np.int64)
    closed = np.zeros((nb, 3), dtype=bool)
    padded = grid.in_padded
    in_patch_nodes = grid.patch_nodes
    for p in range(nb):
        rows: list[dict[int, float] | None] = [None] * grid.n_nodes
        for k, node in enumerate(in_patch_nodes):
            rows[node] = {int(table[p, k]): 1.0}
        fans = [topology.fan(p, slot) for slot in range(3)]
        for slot, fan in enumerate(fans):
            degree[p, slot], closed[p, slot] = fan.degree, fan.closed
        for node in np.flatnonzero(template.corner >= 0):
            fan = fans[template.corner[node]]
            r, u = int(template.radius[node]), int(template.position[node])
            mu3 = _mesh_position(r, u, fan)
            if mu3 is None:
                continue
            low, rest = divmod(mu3, 3)
            row = {_ring_vertex(low, r, fan, table, n): 1.0 - rest / 3}
            if rest:
                upper = _ring_vertex(low + 1, r, fan, table, n)
                row[upper] = row.get(upper, 0.0) + rest / 3
            rows[node] = row
        missing = np.flatnonzero(padded & np.array([row is None for row in rows]))
        if missing.size:
            filled = np.flatnonzero(padded & np.array([row is not None for row in rows]))
            for target, sources in zip(missing, _nearest(filled, grid.coords, missing)):
                rows[target] = _mean([rows[s] for s in sources])
        for node, sources in template.completion:
            rows[node] = _mean([rows[s] for s in sources])
        rows_all.append(rows)
    width = max(len(row) for rows in rows_all for row in rows)
    index = np.zeros((nb, grid.n_nodes, width), dtype=np.int64)
    weight = np.zeros((nb, grid.n_nodes, width))
    for p, rows in enumerate(rows_all):
        for node, row in enumerate(rows):
            index[p, node, : len(row)] = list(row.keys())
            weight[p, node, : len(row)] = list(row.values())
    return PatchPadding(grid, index, weight, topology.boundary.copy(), degree, closed)


def _mean(rows: list[dict[int, float]]) -> dict[int, float]:
    out: dict[int, float] = {}
    for row in rows:
        for vertex, w in row.items():
            out[vertex] = out.get(vertex, 0.0) + w / len(rows)
    return out


_CACHE: "OrderedDict[tuple, PatchPadding]" = OrderedDict()
_CACHE_SIZE = 64


def patch_padding(patch_vertices: np.ndarray, level: int, padding: int = 2) -> PatchPadding:
    """The padded patch tables of an SR mesh from its patch table ``(nb, P)`` (Algorithm 2).

    Cached in memory by the table's content (a joint model adding the same connectivity twice,
    or a reloaded model, does not rebuild it).

    Raises:
        ValueError: the table does not fit ``level``, or ``padding`` exceeds the patch side.
    """
    table = np.ascontiguousarray(np.asarray(patch_vertices, dtype=np.int64))
    side = 2**level
    if table.ndim != 2 or table.shape[1] != (side + 1) * (side + 2) // 2:
        raise ValueError(f"patch table of shape {table.shape} does not fit refinement level {level} "
                         f"({(side + 1) * (side + 2) // 2} grid points per patch)")
    key = (hashlib.sha1(table.tobytes()).hexdigest(), table.shape, int(level), int(padding))
    if key in _CACHE:
        _CACHE.move_to_end(key)
        return _CACHE[key]
    result = _build(table, int(level), int(padding))
    _CACHE[key] = result
    while len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
    return result


def padding_tensors(padding: PatchPadding, device=None, dtype=torch.float32) -> tuple[torch.Tensor, torch.Tensor]:
    """``(index, weight)`` of :class:`PatchPadding` as tensors for :func:`pad_patches`."""
    return (torch.as_tensor(padding.index, dtype=torch.long, device=device),
            torch.as_tensor(padding.weight, dtype=dtype, device=device))


def pad_patches(vertices: torch.Tensor, index: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
    """``(B, n, d)`` vertex values → ``(B, nb, n_nodes, d)`` padded patches (one gather)."""
    gathered = vertices[:, index]  # (B, nb, n_nodes, K, d)
    return torch.einsum("bpnkd,pnk->bpnd", gathered, weight.to(vertices.dtype))
