"""Adapted Garland–Heckbert mesh coarsening (§6.1, eqs. 6.1–6.3).

Edges are contracted one at a time, always the cheapest, until the face count ``k`` drops to the
target ``k*`` or below. The cost of contracting ``(v, w)`` into ``v̄`` is

    c((v, w)) = Δ(v̄) + λ_E · r_max,E((v, w)) + λ_F · r_max,F((v, w)),

where Δ is the quadric error (6.1) — the sum of squared distances of ``v̄`` to the planes of
the faces around ``v`` and ``w``, approximated by summed quadrics [GH97] — and the
regularizers are the longest edge (6.2) and the largest face (6.3) touching ``v`` or ``w`` in
the current mesh. ``v̄`` minimizes Δ (a 3×3 solve); when that system is singular or its
solution lies far from the edge, the best of the two end points and the midpoint is used.

Once fewer than ``k_nm`` (``manifold_guard_faces``) faces remain, a contraction is refused if it
would create a non-manifold edge or vertex: the link condition ``Lk(v) ∩ Lk(w) = Lk(vw)``
[Dey et al. 1999], with boundaries handled by coning them to a virtual vertex (so two boundary
vertices joined by an interior edge may not be merged, and a triangular hole is not closed into a
double edge), and with common link edges refused (they would produce duplicate faces, as when
contracting an edge of a tetrahedron). Link-condition contractions cannot disconnect a
component. At every stage two further rules hold (standard QEM hygiene, not in the thesis
text): a contraction may not turn any surviving face's normal by more than
``arccos(min_normal_dot)`` or make a face degenerate (fold-overs), and it may not remove the last
face of a connected component, so no component disappears. Components are never merged,
since only edges are contracted.

Costs are computed in coordinates scaled to a unit bounding-box diagonal, so ``edge_weight``
(λ_E, a length) and ``area_weight`` (λ_F, an area) mean the same on every mesh; the quadric
error is unweighted as in (6.1). With ``preserve_boundary`` each boundary edge adds a
``boundary_weight``-weighted quadric of the plane through it perpendicular to its face, the
usual GH treatment, which keeps boundary vertices on the original border.

Input clean-up (reported in the result): exact duplicate vertex positions are merged, faces that
then repeat a vertex are dropped, and repeated faces (the same vertex set) are kept once;
zero-area faces with three distinct vertices are kept and removed by contraction (their plane
quadric is zero). Vertices used by no face are dropped (``vertex_map`` = -1).

Why hand-written: ``fast_simplification``/``pyfqmr`` and ``igl.decimate``/``qslim`` offer plain
QEM only; none takes the regularizers (6.2)/(6.3) nor a face-count-dependent manifold guard. Nor
does a hybrid work, letting ``fast_simplification`` do the first, unguarded stretch: what it
leaves non-manifold (the GALLOP elephant: 2 non-manifold edges) the guard can no longer undo.
The algorithm is sequential. The set-up (quadrics, regularizers, initial costs) is vectorized;
the contraction loop runs compiled (numba, ``meshae.remesh._coarsen_kernels``, the default
``backend="numba"``) or as the plain-Python reference (``backend="python"``, the only loop
before issue 11, 15–30× slower): the same algorithm and the same float operations in the same
order, so the same coarse mesh bit for bit (tested). Per contraction the work is O(local degree)
(per-vertex face lists, a binary heap with lazy invalidation through per-vertex version
counters). Heap keys are lower bounds of the current cost: an edge whose regularizer grew since
it was pushed is pushed again with its new cost when it surfaces, and a vertex whose regularizer
shrank gets a new version so that its edges are pushed again at once. Refused edges are set
aside until a contraction changes their neighbourhood, then reconsidered; when the heap runs dry
above the target, a ValueError says where and why it stopped.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from meshae.geometry.mesh import triangle_areas, validate_arrays

__all__ = ["BACKENDS", "CoarseningResult", "coarsen"]

BACKENDS = ("numba", "python")
_FAR_FACTOR = 3.0  # an optimal point farther than this many edge lengths from the midpoint is rejected
_REJECTIONS = ("rejected_manifold", "rejected_normal_flip", "rejected_component")


@dataclass(frozen=True, eq=False)
class CoarseningResult:
    """Outcome of :func:`coarsen`.

    Attributes:
        vertices: ``(b, 3)`` coarse vertex positions (original units).
        faces: ``(k, 3)`` coarse faces, ``k <= target_faces``.
        collapses: number of edge contractions performed.
        vertex_map: ``(n_orig,)`` index of the coarse vertex each original vertex was merged
            into (-1 for vertices used by no face).
        info: clean-up and rejection counts (``merged_duplicate_vertices``,
            ``dropped_degenerate_faces``, ``dropped_duplicate_faces``, ``rejected_manifold``,
            ``rejected_normal_flip``, ``rejected_component``).
    """

    vertices: np.ndarray
    faces: np.ndarray
    collapses: int
    vertex_map: np.ndarray
    info: dict = field(default_factory=dict)


@dataclass(eq=False)
class _Problem:
    """Everything the contraction loop starts from, in unit-diagonal coordinates (§6.1)."""

    pos: np.ndarray  # (n, 3), updated as vertices move
    quadrics: np.ndarray  # (n, 4, 4) summed quadrics (6.1), updated as vertices merge
    faces: np.ndarray  # (m, 3)
    component: np.ndarray  # (n,) connected component of each vertex
    longest: np.ndarray  # (n,) longest edge at each vertex (6.2); zeros when not regularized
    largest: np.ndarray  # (n,) largest face at each vertex (6.3)
    edges: np.ndarray  # (e, 2) initial edges, v < w
    target_faces: int
    guard_faces: int
    edge_weight: float
    area_weight: float
    min_normal_dot: float

    @property
    def regularized(self) -> bool:
        return self.edge_weight > 0 or self.area_weight > 0

    def initial_entries(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Heap keys ``Δ + λ_E r_E + λ_F r_F`` (6.1–6.3), Δ and v̄ of the initial edges (for the
        reference loop; the compiled one computes the same in ``_initial_heap``)."""
        v, w = self.edges[:, 0], self.edges[:, 1]
        targets, errors = _contraction_targets(self.quadrics[v] + self.quadrics[w], self.pos[v], self.pos[w])
        regularizer = self.edge_weight * np.maximum(self.longest[v], self.longest[w]) + self.area_weight * np.maximum(
            self.largest[v], self.largest[w]
        )
        return errors + regularizer, errors, targets


@dataclass(eq=False)
class _Outcome:
    """What the contraction loop returns."""

    faces: np.ndarray  # (m, 3) with merged vertices renamed
    alive: np.ndarray  # (m,) bool
    merged_into: np.ndarray  # (n,) the vertex each one was contracted into (itself if none)
    face_count: int
    collapses: int
    rejected: dict


# --------------------------------------------------------------------------- quadrics (6.1)


def _plane_quadrics(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-face fundamental quadrics ``p pᵀ`` of the unit-normal plane ``p = (n, -n·a)`` (eq. 6.1)."""
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    normal = _cross(b - a, c - a)
    norm = np.linalg.norm(normal, axis=1)
    unit = np.divide(normal, norm[:, None], out=np.zeros_like(normal), where=norm[:, None] > 0)
    plane = np.column_stack([unit, -np.einsum("ij,ij->i", unit, a)])
    return plane[:, :, None] * plane[:, None, :], unit


def _boundary_quadrics(
    vertices: np.ndarray, faces: np.ndarray, unit_normals: np.ndarray, weight: float
) -> tuple[np.ndarray, np.ndarray]:
    """Quadrics of the planes through each boundary edge perpendicular to its face, per edge end
    (the usual GH border treatment; §6.1 keeps holes, this keeps their shape)."""
    half = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    owner = np.repeat(np.arange(len(faces)), 3)
    _, inverse, counts = np.unique(_edge_keys(half, len(vertices)), return_inverse=True, return_counts=True)
    boundary = counts[inverse] == 1
    if not boundary.any():
        return np.empty((0, 4, 4)), np.empty((0, 2), dtype=np.int64)
    ends = half[boundary]
    direction = vertices[ends[:, 1]] - vertices[ends[:, 0]]
    normal = _cross(direction, unit_normals[owner[boundary]])
    norm = np.linalg.norm(normal, axis=1)
    unit = np.divide(normal, norm[:, None], out=np.zeros_like(normal), where=norm[:, None] > 0)
    plane = np.column_stack([unit, -np.einsum("ij,ij->i", unit, vertices[ends[:, 0]])])
    return weight * plane[:, :, None] * plane[:, None, :], ends


def _vertex_quadrics(pos: np.ndarray, faces: np.ndarray, boundary_weight: float | None) -> np.ndarray:
    """``(n, 4, 4)``: per vertex, the sum of the quadrics of its faces' planes (6.1, [GH97]), plus
    the border-plane quadrics of its boundary edges unless ``boundary_weight`` is None.

    Summed in the order faces × corners, then boundary edges × ends, one ``bincount`` per entry:
    the same sums as ``np.add.at`` over ``(k, 4, 4)`` blocks, bit for bit, several times faster.
    """
    face_quadrics, unit_normals = _plane_quadrics(pos, faces)
    index, blocks, repeats = [faces[:, 0], faces[:, 1], faces[:, 2]], [face_quadrics], [3]
    if boundary_weight is not None:
        edge_quadrics, ends = _boundary_quadrics(pos, faces, unit_normals, boundary_weight)
        index += [ends[:, 0], ends[:, 1]]
        blocks.append(edge_quadrics)
        repeats.append(2)
    index = np.concatenate(index)
    summed = np.empty((len(pos), 4, 4))
    for i in range(4):
        for j in range(4):
            weights = np.concatenate([np.tile(block[:, i, j], r) for block, r in zip(blocks, repeats)])
            summed[:, i, j] = np.bincount(index, weights, minlength=len(pos))
    return summed


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of ``(..., 3)`` arrays (``np.cross`` is slow on small batches)."""
    return np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        axis=-1,
    )


def _contraction_targets(
    quadrics: np.ndarray, first: np.ndarray, second: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Optimal positions ``v̄`` and their quadric errors Δ(v̄) (6.1) for a batch of edges.

    ``quadrics`` are the summed ``(k, 4, 4)`` quadrics, ``first``/``second`` the ``(k, 3)`` end
    points. ``v̄ = -A⁻¹ b`` through the adjugate of the symmetric 3×3 block ``A`` (explicit
    cofactors: this runs once per contraction on a handful of edges, where a batched
    ``np.linalg.solve`` costs more in overhead than in arithmetic). Where ``A`` is singular
    (flat or straight regions) or ``v̄`` lies far from the edge, the best of the end points and
    the midpoint is taken.
    """
    a00, a01, a02 = quadrics[:, 0, 0], quadrics[:, 0, 1], quadrics[:, 0, 2]
    a11, a12, a22 = quadrics[:, 1, 1], quadrics[:, 1, 2], quadrics[:, 2, 2]
    b = quadrics[:, :3, 3]
    c = quadrics[:, 3, 3]
    c00 = a11 * a22 - a12 * a12
    c01 = a02 * a12 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    c11 = a00 * a22 - a02 * a02
    c12 = a01 * a02 - a00 * a12
    c22 = a00 * a11 - a01 * a01
    det = a00 * c00 + a01 * c01 + a02 * c02
    trace = a00 + a11 + a22
    solvable = np.abs(det) > 1e-9 * trace**3 + 1e-300
    safe = np.where(solvable, det, 1.0)
    optimum = -np.stack(
        [
            c00 * b[:, 0] + c01 * b[:, 1] + c02 * b[:, 2],
            c01 * b[:, 0] + c11 * b[:, 1] + c12 * b[:, 2],
            c02 * b[:, 0] + c12 * b[:, 1] + c22 * b[:, 2],
        ],
        axis=1,
    ) / safe[:, None]
    midpoint = 0.5 * (first + second)
    length_sq = ((first - second) ** 2).sum(axis=1)
    near = ((optimum - midpoint) ** 2).sum(axis=1) <= (_FAR_FACTOR * _FAR_FACTOR) * length_sq
    optimum = np.where((solvable & near)[:, None], optimum, midpoint)
    candidates = np.stack([first, second, midpoint, optimum], axis=1)  # (k, 4, 3)
    homogeneous = np.concatenate([candidates, np.ones(candidates.shape[:2] + (1,))], axis=2)
    errors = np.einsum("kci,kij,kcj->kc", homogeneous, quadrics, homogeneous, optimize=False)
    best = np.argmin(errors, axis=1)
    rows = np.arange(len(best))
    return candidates[rows, best], np.maximum(errors[rows, best], 0.0)


def _clean(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict]:
    """Merge exact duplicate vertices, drop faces repeating a vertex and repeated faces."""
    first_index, merged = _first_of_equal_rows(vertices)
    # keep the original order of first occurrences so that indices stay recognizable
    order = np.argsort(first_index)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    vertex_map = rank[merged]
    clean_vertices = vertices[first_index[order]]
    faces = vertex_map[faces]
    repeats = (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 0] == faces[:, 2])
    faces = faces[~repeats]
    keep, _ = _first_of_equal_rows(np.sort(faces, axis=1))
    dropped_duplicates = len(faces) - len(keep)
    faces = faces[np.sort(keep)]
    info = {
        "merged_duplicate_vertices": int(len(vertices) - len(clean_vertices)),
        "dropped_degenerate_faces": int(repeats.sum()),
        "dropped_duplicate_faces": int(dropped_duplicates),
    }
    return clean_vertices, faces, vertex_map, info


def _first_of_equal_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(rows, axis=0, return_index=True, return_inverse=True)[1:]`` through a stable
    ``lexsort`` (several times faster): per distinct row in sorted order the index of its first
    occurrence, and per row the number of its distinct row."""
    order = np.lexsort(rows.T[::-1])
    ordered = rows[order]
    new = np.empty(len(rows), dtype=bool)
    new[:1] = True
    np.any(ordered[1:] != ordered[:-1], axis=1, out=new[1:])
    inverse = np.empty(len(rows), dtype=np.int64)
    inverse[order] = np.cumsum(new) - 1
    return order[new], inverse


# --------------------------------------------------------------------------- regularizers (6.2, 6.3), edges


def _vertex_regularizers(pos: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per vertex, the longest incident edge (6.2) and the largest incident face (6.3); the
    regularizer of an edge is the larger of its end points' values."""
    tri = pos[faces]
    lengths = np.linalg.norm(tri - np.roll(tri, -1, axis=1), axis=2)  # edges (0,1), (1,2), (2,0)
    areas = triangle_areas(tri)
    longest, largest = np.zeros(len(pos)), np.zeros(len(pos))
    for k in range(3):
        np.maximum.at(longest, faces[:, k], np.maximum(lengths[:, k], lengths[:, k - 1]))
        np.maximum.at(largest, faces[:, k], areas)
    return longest, largest


def _edge_keys(pairs: np.ndarray, n: int) -> np.ndarray:
    """One int64 per undirected edge: ``min · n + max``."""
    return np.minimum(pairs[:, 0], pairs[:, 1]) * n + np.maximum(pairs[:, 0], pairs[:, 1])


def _unique_edges(faces: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The mesh's edges ``(e, 2)`` (``v < w``, sorted) and how many faces hold each."""
    keys, counts = np.unique(_edge_keys(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), n), return_counts=True)
    return np.column_stack([keys // n, keys % n]), counts


def _minimum_faces(faces: np.ndarray, component: np.ndarray) -> int:
    """A lower bound on the reachable face count: 4 per closed component, 1 per open one."""
    edges, counts = _unique_edges(faces, len(component))
    open_component = np.zeros(component.max() + 1, dtype=bool)
    open_component[component[edges[counts == 1, 0]]] = True
    used = np.unique(component[faces[:, 0]])
    return int(np.where(open_component[used], 1, 4).sum())


# --------------------------------------------------------------------------- collapse loop, reference


class _PythonLoop:
    """The contraction loop of §6.1 in plain Python (``backend="python"``): the reference that
    ``meshae.remesh._coarsen_kernels.collapse`` compiles, O(local degree) per contraction.

    State: per-vertex face sets, a heap of ``(key, Δ, v, w, version v, version w, v̄)``, the
    edges set aside by a refusal (``parked``) and the rejection counts.
    """

    def __init__(self, problem: _Problem):
        self.p = problem
        self.pos, self.quadrics = problem.pos, problem.quadrics
        self.coords = problem.pos.tolist()  # plain-Python copy of `pos` for the fold test
        self.faces = problem.faces.copy()
        self.face_list = problem.faces.tolist()
        n, m = len(problem.pos), len(problem.faces)
        self.alive = np.ones(m, dtype=bool)
        self.vertex_faces: list[set[int]] = [set() for _ in range(n)]
        for f, (a, b, c) in enumerate(self.face_list):
            self.vertex_faces[a].add(f)
            self.vertex_faces[b].add(f)
            self.vertex_faces[c].add(f)
        self.merged_into = np.arange(n)
        self.version = [0] * n
        component = problem.component
        self.component_faces = np.bincount(component[problem.faces[:, 0]], minlength=component.max() + 1).tolist()
        self.component = component.tolist()
        self.longest, self.largest = problem.longest.tolist(), problem.largest.tolist()
        self.face_count, self.collapses = m, 0
        self.parked: dict[int, set[int]] = {}
        self.rejected = dict.fromkeys(_REJECTIONS, 0)
        keys, errors, targets = (values.tolist() for values in problem.initial_entries())
        self.heap = [
            (key, error, v, w, 0, 0, target)
            for (v, w), key, error, target in zip(problem.edges.tolist(), keys, errors, targets)
        ]
        heapq.heapify(self.heap)

    def run(self) -> _Outcome:
        """Contract the cheapest admissible edge until at most ``k*`` faces remain."""
        while self.face_count > self.p.target_faces and self.heap:
            candidate = self._next_candidate()
            if candidate is None:
                continue
            v, w, target, shared = candidate
            reason = self._refusal(v, w, target, shared)
            if reason:
                self._park(v, w, reason)
                continue
            self._contract(v, w, target, shared)
            self._requeue(v)
        return _Outcome(self.faces, self.alive, self.merged_into, self.face_count, self.collapses, self.rejected)

    def _regularizer(self, v: int, w: int) -> float:
        """``λ_E r_max,E((v, w)) + λ_F r_max,F((v, w))`` (6.2, 6.3)."""
        return self.p.edge_weight * max(self.longest[v], self.longest[w]) + self.p.area_weight * max(
            self.largest[v], self.largest[w]
        )

    def _next_candidate(self):
        """Pop the cheapest entry; ``(v, w, v̄, faces on the edge)`` if it is current, else None
        (stale entries are dropped, those whose regularizer grew are pushed again)."""
        key, error, v, w, version_v, version_w, target = heapq.heappop(self.heap)
        merged, version = self.merged_into, self.version
        if merged[v] != v or merged[w] != w or version[v] != version_v or version[w] != version_w:
            return None
        current = error + self._regularizer(v, w)
        if current > key + 1e-12 * (1.0 + abs(key)):
            heapq.heappush(self.heap, (current, error, v, w, version_v, version_w, target))
            return None
        shared = self.vertex_faces[v] & self.vertex_faces[w]
        return (v, w, target, shared) if shared else None  # no shared face: the edge is gone

    # ---------------------------------------------------------------- validity checks

    def _refusal(self, v: int, w: int, target: list[float], shared: set[int]) -> str | None:
        """Why contracting ``(v, w)`` to ``target`` is refused, or None: it would remove the last
        face of a component; below ``k_nm`` it breaks the link condition (§6.1); it folds a face."""
        if self.component_faces[self.component[v]] - len(shared) < 1:
            return "rejected_component"
        if self.face_count < self.p.guard_faces and not self._link_condition(v, w, shared):
            return "rejected_manifold"
        if self._folds(v, w, target, shared):
            return "rejected_normal_flip"
        return None

    def _neighbours(self, x: int) -> set[int]:
        ring: set[int] = set()
        for f in self.vertex_faces[x]:
            ring.update(self.face_list[f])
        ring.discard(x)
        return ring

    def _on_boundary(self, x: int) -> bool:
        seen: dict[int, int] = {}
        for f in self.vertex_faces[x]:
            for u in self.face_list[f]:
                if u != x:
                    seen[u] = seen.get(u, 0) + 1
        return any(count == 1 for count in seen.values())

    def _link_condition(self, v: int, w: int, shared: set[int]) -> bool:
        """``Lk(v) ∩ Lk(w) = Lk(vw)`` [Dey et al. 1999], the border coned to a virtual vertex."""
        face_list, vertex_faces = self.face_list, self.vertex_faces
        opposite = {u for f in shared for u in face_list[f] if u != v and u != w}
        if (self._neighbours(v) & self._neighbours(w)) != opposite:
            return False
        if len(shared) != 1 and self._on_boundary(v) and self._on_boundary(w):
            return False  # the virtual boundary vertex is a common neighbour off the edge link
        link_v = {frozenset(u for u in face_list[f] if u != v) for f in vertex_faces[v] - shared}
        link_w = {frozenset(u for u in face_list[f] if u != w) for f in vertex_faces[w] - shared}
        return not (link_v & link_w)

    def _folds(self, v: int, w: int, target: list[float], shared: set[int]) -> bool:
        """Would moving v and w to ``target`` flip (normal turned below ``min_normal_dot``) or
        flatten a surviving face? Pure Python: a handful of faces, where numpy's overhead dominates."""
        tx, ty, tz = target
        coords, min_dot = self.coords, self.p.min_normal_dot
        for end_faces in (self.vertex_faces[v], self.vertex_faces[w]):
            for f in end_faces:
                if f in shared:
                    continue
                i, j, k = self.face_list[f]
                p, a, b = (i, j, k) if i in (v, w) else ((j, k, i) if j in (v, w) else (k, i, j))
                px, py, pz = coords[p]
                ax, ay, az = coords[a]
                bx, by, bz = coords[b]
                ux, uy, uz, qx, qy, qz = ax - px, ay - py, az - pz, bx - px, by - py, bz - pz
                ox, oy, oz = uy * qz - uz * qy, uz * qx - ux * qz, ux * qy - uy * qx
                old_sq = ox * ox + oy * oy + oz * oz
                if old_sq <= 1e-28:
                    continue  # a degenerate face has no normal to keep
                ux, uy, uz, qx, qy, qz = ax - tx, ay - ty, az - tz, bx - tx, by - ty, bz - tz
                nx, ny, nz = uy * qz - uz * qy, uz * qx - ux * qz, ux * qy - uy * qx
                new_sq = nx * nx + ny * ny + nz * nz
                if new_sq <= 1e-24 * old_sq or ox * nx + oy * ny + oz * nz < min_dot * (old_sq * new_sq) ** 0.5:
                    return True
        return False

    def _park(self, v: int, w: int, reason: str) -> None:
        """Set a refused edge aside until a contraction changes its neighbourhood."""
        self.rejected[reason] += 1
        self.parked.setdefault(v, set()).add(w)
        self.parked.setdefault(w, set()).add(v)

    # ---------------------------------------------------------------- one contraction

    def _kill(self, f: int) -> None:
        self.alive[f] = False
        for u in self.face_list[f]:
            self.vertex_faces[u].discard(f)

    def _contract(self, v: int, w: int, target: list[float], shared: set[int]) -> None:
        """Contract ``w`` into ``v`` at ``target``; the quadrics add up (Δ of v̄ per [GH97])."""
        removed = len(shared)
        for f in shared:
            self._kill(f)
        for f in self.vertex_faces[w]:
            row = self.face_list[f]
            k = row.index(w)
            row[k] = v
            self.faces[f, k] = v
            self.vertex_faces[v].add(f)
        self.vertex_faces[w] = set()
        self.merged_into[w] = v
        self.coords[v] = target
        self.pos[v] = target
        self.quadrics[v] += self.quadrics[w]
        self.version[v] += 1
        # repeated faces (possible where the link condition is not enforced): keep one copy
        seen_faces: set[tuple[int, ...]] = set()
        for f in sorted(self.vertex_faces[v]):
            key_face = tuple(sorted(self.face_list[f]))
            if key_face in seen_faces:
                self._kill(f)
                removed += 1
            else:
                seen_faces.add(key_face)
        self.face_count -= removed
        self.component_faces[self.component[v]] -= removed
        self.collapses += 1

    def _refreshed_regularizers(self, vertices: list[int]) -> set[int]:
        """Recompute (6.2)/(6.3) at ``vertices``; returns those whose value shrank."""
        pairs_f = [(x, f) for x in vertices for f in self.vertex_faces[x]]
        if not pairs_f:
            return set()
        xs = np.fromiter((x for x, _ in pairs_f), dtype=np.int64, count=len(pairs_f))
        fs = np.fromiter((f for _, f in pairs_f), dtype=np.int64, count=len(pairs_f))
        tri = self.pos[self.faces[fs]]
        dist = np.linalg.norm(tri - self.pos[xs][:, None, :], axis=2)  # 0 at x itself
        area = triangle_areas(tri)
        order = np.argsort(xs, kind="stable")
        xs_sorted = xs[order]
        starts = np.flatnonzero(np.r_[True, xs_sorted[1:] != xs_sorted[:-1]])
        new_longest = np.maximum.reduceat(dist.max(axis=1)[order], starts)
        new_largest = np.maximum.reduceat(area[order], starts)
        shrunk = set()
        for x, lo, la in zip(xs_sorted[starts].tolist(), new_longest.tolist(), new_largest.tolist()):
            if lo < self.longest[x] or la < self.largest[x]:
                shrunk.add(x)  # its edges' keys would be too high: push them again
            self.longest[x], self.largest[x] = lo, la
        return shrunk

    def _requeue(self, v: int) -> None:
        """After contracting into ``v``: refresh the regularizers around it, give the vertices whose
        regularizer shrank a new version, and push their edges and the parked ones nearby again."""
        ring = self._neighbours(v)
        stale = {v}
        if self.p.regularized:
            stale |= self._refreshed_regularizers([v, *ring])
        pending: set[tuple[int, int]] = set()
        for x in stale:
            if x != v:
                self.version[x] += 1
            for y in self._neighbours(x):
                pending.add((x, y) if x < y else (y, x))
        for x in [v, *ring]:
            for y in self.parked.pop(x, ()):
                if self.merged_into[y] == y and y != x:
                    pending.add((x, y) if x < y else (y, x))
        self._push([(a, b) for a, b in pending if self.vertex_faces[a] & self.vertex_faces[b]])

    def _push(self, pairs: list[tuple[int, int]]) -> None:
        if not pairs:
            return
        arr = np.asarray(pairs, dtype=np.int64)
        targets, errors = _contraction_targets(
            self.quadrics[arr[:, 0]] + self.quadrics[arr[:, 1]], self.pos[arr[:, 0]], self.pos[arr[:, 1]]
        )
        version = self.version
        for (v, w), error, target in zip(pairs, errors.tolist(), targets.tolist()):
            heapq.heappush(self.heap, (error + self._regularizer(v, w), error, v, w, version[v], version[w], target))


# --------------------------------------------------------------------------- collapse loop, compiled


def _numba_loop(problem: _Problem) -> _Outcome:
    """The same loop compiled (``meshae.remesh._coarsen_kernels``; numba imported on first use)."""
    from meshae.remesh import _coarsen_kernels as kernels

    faces = np.ascontiguousarray(problem.faces, dtype=np.int64).copy()
    component_faces = np.bincount(problem.component[faces[:, 0]], minlength=problem.component.max() + 1)
    merged_into, alive, face_count, collapses, rejected = kernels.collapse(
        problem.pos, problem.quadrics, faces, problem.component.astype(np.int64), component_faces.astype(np.int64),
        problem.longest.copy(), problem.largest.copy(), np.ascontiguousarray(problem.edges, dtype=np.int64),
        problem.target_faces, problem.guard_faces, float(problem.edge_weight), float(problem.area_weight),
        float(problem.min_normal_dot), problem.regularized,
    )
    counts = dict(zip(_REJECTIONS, (int(r) for r in rejected)))
    return _Outcome(faces, alive, merged_into, int(face_count), int(collapses), counts)


_LOOPS = {"numba": _numba_loop, "python": lambda problem: _PythonLoop(problem).run()}


# --------------------------------------------------------------------------- the coarsening


def coarsen(
    vertices: np.ndarray,
    faces: np.ndarray,
    target_faces: int,
    *,
    edge_weight: float = 0.0,
    area_weight: float = 0.0,
    manifold_guard_faces: int | None = None,
    preserve_boundary: bool = True,
    boundary_weight: float = 100.0,
    min_normal_dot: float = 0.0,
    backend: str = "numba",
) -> CoarseningResult:
    """Coarsen a triangle mesh to at most ``target_faces`` faces (§6.1).

    Args:
        vertices, faces: the irregular mesh (any triangle soup: holes, several components,
            non-manifold edges, duplicate vertices and degenerate faces are accepted).
        target_faces: ``k*``; contraction stops at the first face count ``<= k*``. A closed
            manifold mesh loses exactly two faces per contraction (one per boundary edge, more
            on a non-manifold edge), so an odd target on a closed mesh ends at ``k* - 1``.
        edge_weight: λ_E ≥ 0 of the edge-length regularizer (6.2) (unit-diagonal coordinates).
        area_weight: λ_F ≥ 0 of the face-area regularizer (6.3).
        manifold_guard_faces: ``k_nm``; below this face count, contractions creating
            non-manifold edges/vertices are refused. Default ``10 * target_faces`` (the thesis
            gives no value; on the GALLOP horse and elephant this default yields manifold base
            meshes, 2 × target left a pinched vertex on the horse and non-manifold edges on the
            elephant, a guard from the start keeps every hole of the input).
        preserve_boundary: add boundary-plane quadrics so the border keeps its shape.
        boundary_weight: weight of those quadrics relative to a face plane.
        min_normal_dot: refuse a contraction if a surviving face's unit normal changes by a dot
            product below this (0: no face may turn by more than 90°).
        backend: ``"numba"`` (compiled loop, default; numba is imported on first use) or
            ``"python"`` (the reference loop: the same result bit for bit, 15–30× slower).

    Raises:
        MeshDataError: malformed arrays.
        ValueError: bad parameters, or ``target_faces`` cannot be reached (below the topological
            minimum of 4 faces per closed and 1 per open component, or no admissible contraction
            left): the message gives the reached count and why.
    """
    vertices, faces = validate_arrays(vertices, faces, source="coarsen input")
    target_faces, guard_faces = _checked_parameters(
        vertices, target_faces, edge_weight, area_weight, manifold_guard_faces, backend
    )
    n_original = len(vertices)
    points, faces, clean_map, info = _clean(vertices, faces)
    component = _checked_components(points, faces, target_faces)
    if len(faces) <= target_faces:
        alive, identity = np.ones(len(faces), bool), np.arange(len(points))
        return _result(points, faces, alive, identity, clean_map, n_original, 0, info, 1.0, 0.0)

    pos, center, scale = _unit_diagonal(points, faces)
    problem = _problem(
        pos, faces, component, target_faces, guard_faces, edge_weight, area_weight, min_normal_dot,
        boundary_weight if preserve_boundary else None,
    )
    outcome = _LOOPS[backend](problem)
    info.update(outcome.rejected)
    if outcome.face_count > target_faces:
        reasons = ", ".join(
            f"{count} {name.split('_', 1)[1].replace('_', ' ')}" for name, count in outcome.rejected.items()
        )
        raise ValueError(
            f"coarsen: stopped at {outcome.face_count} faces, target {target_faces}: no admissible edge "
            f"contraction remains (rejections so far: {reasons}; the manifold guard applies below "
            f"{guard_faces} faces)"
        )
    return _result(
        problem.pos, outcome.faces, outcome.alive, outcome.merged_into, clean_map, n_original,
        outcome.collapses, info, scale, center,
    )


def _checked_parameters(vertices, target_faces, edge_weight, area_weight, manifold_guard_faces, backend):
    """``(k*, k_nm)`` after checking the parameters (ValueError on a bad one)."""
    if vertices.ndim != 2:
        raise ValueError(f"coarsen: vertices must have shape (n, 3), got {vertices.shape}")
    if int(target_faces) != target_faces or target_faces < 1:
        raise ValueError(f"coarsen: target_faces must be a positive integer, got {target_faces!r}")
    if edge_weight < 0 or area_weight < 0:
        raise ValueError(f"coarsen: λ_E and λ_F must be >= 0, got {edge_weight}, {area_weight}")
    if backend not in BACKENDS:
        raise ValueError(f"coarsen: backend must be one of {BACKENDS}, got {backend!r}")
    target_faces = int(target_faces)
    return target_faces, 10 * target_faces if manifold_guard_faces is None else int(manifold_guard_faces)


def _checked_components(points: np.ndarray, faces: np.ndarray, target_faces: int) -> np.ndarray:
    """Connected component per vertex; ValueError if ``k*`` is below the topological minimum."""
    n, m = len(points), len(faces)
    adjacency = coo_matrix((np.ones(3 * m), (faces.ravel(), np.roll(faces, 1, axis=1).ravel())), shape=(n, n))
    _, component = connected_components(adjacency, directed=False)
    minimum = _minimum_faces(faces, component)
    if target_faces < minimum:
        raise ValueError(
            f"coarsen: target of {target_faces} faces is below what the topology allows: the mesh "
            f"has {len(np.unique(component[faces[:, 0]]))} connected components, and each closed one "
            f"needs at least 4 faces and each open one 1 (at least {minimum} faces)"
        )
    return component


def _unit_diagonal(points: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Positions centred and scaled to a unit bounding-box diagonal of the used vertices (so that
    λ_E and λ_F mean the same on every mesh), with the centre and scale."""
    used = np.bincount(faces.ravel(), minlength=len(points)) > 0  # vertices of no face do not set the scale
    used_points = points[used]
    center = 0.5 * (used_points.min(axis=0) + used_points.max(axis=0))
    scale = float(np.linalg.norm(used_points.max(axis=0) - used_points.min(axis=0))) or 1.0
    return (points - center) / scale, center, scale


def _problem(pos, faces, component, target_faces, guard_faces, edge_weight, area_weight, min_normal_dot,
             boundary_weight) -> _Problem:
    """The loop's start: quadrics (6.1), regularizers (6.2, 6.3) and every edge."""
    quadrics = _vertex_quadrics(pos, faces, boundary_weight)
    if edge_weight > 0 or area_weight > 0:
        longest, largest = _vertex_regularizers(pos, faces)
    else:
        longest, largest = np.zeros(len(pos)), np.zeros(len(pos))
    edges, _ = _unique_edges(faces, len(pos))
    return _Problem(
        pos, quadrics, faces, component, longest, largest, edges,
        target_faces, guard_faces, float(edge_weight), float(area_weight), float(min_normal_dot),
    )


def _result(pos, faces_array, face_alive, merged_into, clean_map, n_original, collapses, info, scale, center):
    """The surviving faces and vertices in original units, and each input vertex's coarse vertex."""
    root = merged_into.copy()
    while True:
        nxt = root[root]
        if np.array_equal(nxt, root):
            break
        root = nxt
    kept_faces = faces_array[face_alive]
    used = np.zeros(len(pos), dtype=bool)
    used[kept_faces.ravel()] = True
    new_index = np.full(len(pos), -1, dtype=np.int64)
    new_index[used] = np.arange(int(used.sum()))
    vertex_map = new_index[root[clean_map]]
    return CoarseningResult(
        vertices=pos[used] * scale + center,
        faces=new_index[kept_faces],
        collapses=collapses,
        vertex_map=vertex_map,
        info=info,
    )
