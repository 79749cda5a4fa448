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
QEM only; none takes the regularizers (6.2)/(6.3) nor a face-count-dependent manifold guard.
The algorithm is sequential, so the contraction loop is Python with O(local degree) work per
contraction (per-vertex face sets, a binary heap with lazy invalidation through per-vertex
version counters); all set-up (quadrics, initial costs) is vectorized. Heap keys are lower
bounds of the current cost: an edge whose regularizer grew since it was pushed is pushed again
with its new cost when it surfaces, and a vertex whose regularizer shrank gets a new version so
that its edges are pushed again at once. Refused edges are set aside until a contraction
changes their neighbourhood, then reconsidered; when the heap runs dry above the target, a
ValueError says where and why it stopped.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from meshae.geometry.mesh import triangle_areas, validate_arrays

__all__ = ["CoarseningResult", "coarsen"]

_FAR_FACTOR = 3.0  # an optimal point farther than this many edge lengths from the midpoint is rejected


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
    """Quadrics of the planes through each boundary edge perpendicular to its face, per edge end."""
    half = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    owner = np.repeat(np.arange(len(faces)), 3)
    key = np.sort(half, axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    boundary = counts[inverse.reshape(-1)] == 1
    if not boundary.any():
        return np.empty((0, 4, 4)), np.empty((0, 2), dtype=np.int64)
    ends = half[boundary]
    direction = vertices[ends[:, 1]] - vertices[ends[:, 0]]
    normal = _cross(direction, unit_normals[owner[boundary]])
    norm = np.linalg.norm(normal, axis=1)
    unit = np.divide(normal, norm[:, None], out=np.zeros_like(normal), where=norm[:, None] > 0)
    plane = np.column_stack([unit, -np.einsum("ij,ij->i", unit, vertices[ends[:, 0]])])
    return weight * plane[:, :, None] * plane[:, None, :], ends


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
    unique_vertices, first_index, merged = np.unique(
        vertices, axis=0, return_index=True, return_inverse=True
    )
    merged = merged.reshape(-1)
    # keep the original order of first occurrences so that indices stay recognizable
    order = np.argsort(first_index)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    vertex_map = rank[merged]
    clean_vertices = unique_vertices[order]
    faces = vertex_map[faces]
    repeats = (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 0] == faces[:, 2])
    faces = faces[~repeats]
    _, keep = np.unique(np.sort(faces, axis=1), axis=0, return_index=True)
    dropped_duplicates = len(faces) - len(keep)
    faces = faces[np.sort(keep)]
    info = {
        "merged_duplicate_vertices": int(len(vertices) - len(clean_vertices)),
        "dropped_degenerate_faces": int(repeats.sum()),
        "dropped_duplicate_faces": int(dropped_duplicates),
    }
    return clean_vertices, faces, vertex_map, info


def _minimum_faces(faces: np.ndarray, component: np.ndarray) -> int:
    """A lower bound on the reachable face count: 4 per closed component, 1 per open one."""
    key = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    edges, counts = np.unique(key, axis=0, return_counts=True)
    open_component = np.zeros(component.max() + 1, dtype=bool)
    open_component[component[edges[counts == 1, 0]]] = True
    used = np.unique(component[faces[:, 0]])
    return int(np.where(open_component[used], 1, 4).sum())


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

    Raises:
        MeshDataError: malformed arrays.
        ValueError: bad parameters, or ``target_faces`` cannot be reached (below the topological
            minimum of 4 faces per closed and 1 per open component, or no admissible contraction
            left): the message gives the reached count and why.
    """
    vertices, faces = validate_arrays(vertices, faces, source="coarsen input")
    if vertices.ndim != 2:
        raise ValueError(f"coarsen: vertices must have shape (n, 3), got {vertices.shape}")
    if int(target_faces) != target_faces or target_faces < 1:
        raise ValueError(f"coarsen: target_faces must be a positive integer, got {target_faces!r}")
    target_faces = int(target_faces)
    if edge_weight < 0 or area_weight < 0:
        raise ValueError(f"coarsen: λ_E and λ_F must be >= 0, got {edge_weight}, {area_weight}")
    guard_faces = 10 * target_faces if manifold_guard_faces is None else int(manifold_guard_faces)
    n_original = len(vertices)

    points, faces, clean_map, info = _clean(vertices, faces)
    n = len(points)
    m = len(faces)
    adjacency = coo_matrix(
        (np.ones(3 * m), (faces.ravel(), np.roll(faces, 1, axis=1).ravel())), shape=(n, n)
    )
    _, component = connected_components(adjacency, directed=False)
    minimum = _minimum_faces(faces, component)
    if target_faces < minimum:
        raise ValueError(
            f"coarsen: target of {target_faces} faces is below what the topology allows: the mesh "
            f"has {len(np.unique(component[faces[:, 0]]))} connected components, and each closed one "
            f"needs at least 4 faces and each open one 1 (at least {minimum} faces)"
        )
    if m <= target_faces:
        return _result(points, faces, np.ones(m, bool), np.arange(n), clean_map, n_original, 0, info, 1.0, 0.0)

    used_points = points[np.unique(faces)]  # vertices of no face do not set the scale
    center = 0.5 * (used_points.min(axis=0) + used_points.max(axis=0))
    scale = float(np.linalg.norm(used_points.max(axis=0) - used_points.min(axis=0))) or 1.0
    pos = (points - center) / scale

    face_quadrics, unit_normals = _plane_quadrics(pos, faces)
    quadrics = np.zeros((n, 4, 4))
    for k in range(3):
        np.add.at(quadrics, faces[:, k], face_quadrics)
    if preserve_boundary:
        edge_quadrics, ends = _boundary_quadrics(pos, faces, unit_normals, boundary_weight)
        for k in range(2):
            np.add.at(quadrics, ends[:, k], edge_quadrics)

    face_list = faces.tolist()
    face_alive = np.ones(m, dtype=bool)
    vertex_faces: list[set[int]] = [set() for _ in range(n)]
    for f, (a, b, c) in enumerate(face_list):
        vertex_faces[a].add(f)
        vertex_faces[b].add(f)
        vertex_faces[c].add(f)
    merged_into = np.arange(n)
    version = [0] * n
    component_faces = np.bincount(component[faces[:, 0]], minlength=component.max() + 1).tolist()
    component = component.tolist()
    regularized = edge_weight > 0 or area_weight > 0
    longest = [0.0] * n
    largest = [0.0] * n
    if regularized:
        tri = pos[faces]
        lengths = np.linalg.norm(tri - np.roll(tri, -1, axis=1), axis=2)  # edges (0,1), (1,2), (2,0)
        areas = triangle_areas(tri)
        longest_arr = np.zeros(n)
        largest_arr = np.zeros(n)
        for k in range(3):
            np.maximum.at(longest_arr, faces[:, k], np.maximum(lengths[:, k], lengths[:, k - 1]))
            np.maximum.at(largest_arr, faces[:, k], areas)
        longest, largest = longest_arr.tolist(), largest_arr.tolist()

    def regularizer(v: int, w: int) -> float:
        return edge_weight * max(longest[v], longest[w]) + area_weight * max(largest[v], largest[w])

    heap: list[tuple] = []

    def push_edges(pairs: list[tuple[int, int]]) -> None:
        if not pairs:
            return
        arr = np.asarray(pairs, dtype=np.int64)
        targets, errors = _contraction_targets(
            quadrics[arr[:, 0]] + quadrics[arr[:, 1]], pos[arr[:, 0]], pos[arr[:, 1]]
        )
        for (v, w), error, target in zip(pairs, errors.tolist(), targets.tolist()):
            heapq.heappush(heap, (error + regularizer(v, w), error, v, w, version[v], version[w], target))

    all_edges = np.unique(np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)
    initial_targets, initial_errors = _contraction_targets(
        quadrics[all_edges[:, 0]] + quadrics[all_edges[:, 1]], pos[all_edges[:, 0]], pos[all_edges[:, 1]]
    )
    heap = [
        (error + regularizer(v, w), error, v, w, 0, 0, target)
        for (v, w), error, target in zip(
            all_edges.tolist(), initial_errors.tolist(), initial_targets.tolist()
        )
    ]
    heapq.heapify(heap)

    def neighbours(x: int) -> set[int]:
        ring: set[int] = set()
        for f in vertex_faces[x]:
            ring.update(face_list[f])
        ring.discard(x)
        return ring

    def on_boundary(x: int) -> bool:
        seen: dict[int, int] = {}
        for f in vertex_faces[x]:
            for u in face_list[f]:
                if u != x:
                    seen[u] = seen.get(u, 0) + 1
        return any(count == 1 for count in seen.values())

    def link_condition(v: int, w: int, shared: set[int]) -> bool:
        ring_v, ring_w = neighbours(v), neighbours(w)
        opposite = {u for f in shared for u in face_list[f] if u != v and u != w}
        if (ring_v & ring_w) != opposite:
            return False
        boundary_v, boundary_w = on_boundary(v), on_boundary(w)
        if boundary_v and boundary_w and len(shared) != 1:
            return False  # the virtual boundary vertex is a common neighbour off the edge link
        link_v = {frozenset(u for u in face_list[f] if u != v) for f in vertex_faces[v] - shared}
        link_w = {frozenset(u for u in face_list[f] if u != w) for f in vertex_faces[w] - shared}
        return not (link_v & link_w)

    coords = pos.tolist()  # plain-Python copy of `pos` for the per-contraction fold test

    def folds(v: int, w: int, target: list[float], shared: set[int]) -> bool:
        """Would moving v and w to ``target`` flip or flatten a surviving face? (pure Python: a
        handful of faces, where numpy's per-call overhead dominates)."""
        tx, ty, tz = target
        for end_faces in (vertex_faces[v], vertex_faces[w]):
            for f in end_faces:
                if f in shared:
                    continue
                i, j, k = face_list[f]
                if i == v or i == w:
                    p, a, b = i, j, k
                elif j == v or j == w:
                    p, a, b = j, k, i
                else:
                    p, a, b = k, i, j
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
                if new_sq <= 1e-24 * old_sq:
                    return True
                if ox * nx + oy * ny + oz * nz < min_normal_dot * (old_sq * new_sq) ** 0.5:
                    return True
        return False

    faces_array = faces.copy()
    face_count = m
    collapses = 0
    parked: dict[int, set[int]] = {}
    rejected = {"rejected_manifold": 0, "rejected_normal_flip": 0, "rejected_component": 0}

    def park(v: int, w: int, reason: str) -> None:
        """Set a refused edge aside until a contraction changes its neighbourhood."""
        rejected[reason] += 1
        parked.setdefault(v, set()).add(w)
        parked.setdefault(w, set()).add(v)

    while face_count > target_faces and heap:
        key, error, v, w, version_v, version_w, target_position = heapq.heappop(heap)
        if merged_into[v] != v or merged_into[w] != w or version[v] != version_v or version[w] != version_w:
            continue
        current = error + regularizer(v, w)
        if current > key + 1e-12 * (1.0 + abs(key)):
            heapq.heappush(heap, (current, error, v, w, version_v, version_w, target_position))
            continue
        shared = vertex_faces[v] & vertex_faces[w]
        if not shared:
            continue  # the edge no longer exists (its faces were removed as duplicates)

        if component_faces[component[v]] - len(shared) < 1:
            park(v, w, "rejected_component")
            continue
        if face_count < guard_faces and not link_condition(v, w, shared):
            park(v, w, "rejected_manifold")
            continue
        if folds(v, w, target_position, shared):
            park(v, w, "rejected_normal_flip")
            continue

        # contract w into v
        removed = 0
        for f in shared:
            face_alive[f] = False
            removed += 1
            for u in face_list[f]:
                if u != v and u != w:
                    vertex_faces[u].discard(f)
        vertex_faces[v] -= shared
        for f in vertex_faces[w] - shared:
            row = face_list[f]
            k = row.index(w)
            row[k] = v
            faces_array[f, k] = v
            vertex_faces[v].add(f)
        vertex_faces[w] = set()
        merged_into[w] = v
        coords[v] = target_position
        pos[v] = target_position
        quadrics[v] += quadrics[w]
        version[v] += 1
        # repeated faces (possible where the link condition is not enforced): keep one copy
        seen_faces: dict[tuple[int, int, int], int] = {}
        for f in sorted(vertex_faces[v]):
            key_face = tuple(sorted(face_list[f]))
            if key_face in seen_faces:
                face_alive[f] = False
                removed += 1
                for u in face_list[f]:
                    vertex_faces[u].discard(f)
            else:
                seen_faces[key_face] = f
        face_count -= removed
        component_faces[component[v]] -= removed
        collapses += 1

        ring = neighbours(v)
        stale = {v}
        if regularized:
            ring_list = [v, *ring]
            pairs_f = [(x, f) for x in ring_list for f in vertex_faces[x]]
            if pairs_f:
                xs = np.fromiter((x for x, _ in pairs_f), dtype=np.int64, count=len(pairs_f))
                fs = np.fromiter((f for _, f in pairs_f), dtype=np.int64, count=len(pairs_f))
                tri = pos[faces_array[fs]]
                dist = np.linalg.norm(tri - pos[xs][:, None, :], axis=2)  # 0 at x itself
                area = triangle_areas(tri)
                order = np.argsort(xs, kind="stable")
                xs_sorted = xs[order]
                starts = np.flatnonzero(np.r_[True, xs_sorted[1:] != xs_sorted[:-1]])
                new_longest = np.maximum.reduceat(dist.max(axis=1)[order], starts)
                new_largest = np.maximum.reduceat(area[order], starts)
                for x, lo, la in zip(xs_sorted[starts].tolist(), new_longest.tolist(), new_largest.tolist()):
                    if lo < longest[x] or la < largest[x]:
                        stale.add(x)  # its edges' keys would be too high: push them again
                    longest[x], largest[x] = lo, la
        pending: set[tuple[int, int]] = set()
        for x in stale:
            if x != v:
                version[x] += 1
            for y in neighbours(x):
                pending.add((x, y) if x < y else (y, x))
        for x in [v, *ring]:
            for y in parked.pop(x, ()):
                if merged_into[y] == y and y != x:
                    pending.add((x, y) if x < y else (y, x))
        push_edges([(a, b) for a, b in pending if vertex_faces[a] & vertex_faces[b]])

    info.update(rejected)
    if face_count > target_faces:
        reasons = ", ".join(f"{count} {name.split('_', 1)[1].replace('_', ' ')}" for name, count in rejected.items())
        raise ValueError(
            f"coarsen: stopped at {face_count} faces, target {target_faces}: no admissible edge "
            f"contraction remains (rejections so far: {reasons}; the manifold guard applies below "
            f"{guard_faces} faces)"
        )
    return _result(pos, faces_array, face_alive, merged_into, clean_map, n_original, collapses, info, scale, center)


def _result(pos, faces_array, face_alive, merged_into, clean_map, n_original, collapses, info, scale, center):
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
