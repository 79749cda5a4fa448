"""Distances between surface meshes (§2.2.1) and the reconstruction error (§8.2).

* :func:`vertex_mse` — vertex-wise mean squared error, eq. (2.3), for meshes of one connectivity.
* :func:`reconstruction_error` — RecErr, eq. (8.1): the *sum* over vertices of squared distances.
* :func:`chamfer_distance` / :func:`mesh_chamfer_distance` — average chamfer distance, eq. (2.4).
* :func:`hausdorff_distance` — symmetric Hausdorff distance, eq. (2.5), vertices of each mesh to
  the other surface (exact point-to-triangle, or to surface samples as the thesis writes it);
  :func:`remeshing_hausdorff` scales it by ``|V_IR|`` as Table 7.1 (§7.2.3) reports it.
* :func:`sinkhorn_ot_distance` / :func:`sinkhorn_ot_points` — the OT distance of eq. (2.6)
  between area-weighted vertex measures, approximated by the debiased Sinkhorn divergence of
  geomloss (§6.2.3, [FSV+19]).
* Helpers: :func:`vertex_areas` (barycentric 1/3 rule), :func:`sample_surface` (area-uniform,
  seeded), :func:`point_to_surface_distance` (exact, libigl).

Distances are what the field's libraries compute: nearest neighbours by ``scipy.spatial.cKDTree``,
point-to-triangle distances by ``igl.point_mesh_squared_distance``, surface samples by
``trimesh.sample.sample_surface``, Sinkhorn by ``geomloss.SamplesLoss``; what is written here is
the bookkeeping the thesis's definitions add on top (averaging, symmetrization, weights).

Units: every function measures in the coordinates it is given. The thesis normalizes all meshes
into ``[-1, 1]`` before reporting errors (§8.2); doing so is the caller's job.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from meshae.geometry.mesh import Mesh, face_areas, triangle_areas, validate_arrays
from meshae.geometry.mesh import vertex_areas as barycentric_vertex_areas

__all__ = [
    "vertex_mse",
    "reconstruction_error",
    "common_error_split",
    "vertex_areas",
    "sample_surface",
    "chamfer_distance",
    "mesh_chamfer_distance",
    "point_to_surface_distance",
    "hausdorff_distance",
    "remeshing_hausdorff",
    "sinkhorn_ot_points",
    "sinkhorn_ot_distance",
]


# --------------------------------------------------------------------------- input checks


def _is_torch(x: Any) -> bool:
    return type(x).__module__.split(".")[0] == "torch"


def _check_same_vertex_layout(vertices: Any, vertices_rec: Any, what: str) -> None:
    """Both ``(..., n, 3)`` with the same ``n``; leading (batch) dimensions must broadcast."""
    shape_a, shape_b = tuple(vertices.shape), tuple(vertices_rec.shape)
    for name, shape in (("V", shape_a), ("V_rec", shape_b)):
        if len(shape) < 2 or shape[-1] != 3:
            raise ValueError(f"{what}: {name} must have shape (..., n, 3), got {shape}")
    if shape_a[-2] != shape_b[-2]:
        raise ValueError(
            f"{what}: V has {shape_a[-2]} vertices but V_rec has {shape_b[-2]} "
            f"(shapes {shape_a} and {shape_b}); both must share one connectivity and vertex order"
        )
    try:
        np.broadcast_shapes(shape_a[:-2], shape_b[:-2])
    except ValueError:
        raise ValueError(
            f"{what}: batch dimensions of V {shape_a[:-2]} and V_rec {shape_b[:-2]} do not match"
        ) from None


def _points(points: Any, name: str) -> np.ndarray:
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"{name} must be a point set of shape (N, 3), got {points.shape}")
    if points.shape[0] == 0:
        raise ValueError(f"{name} is empty: a distance needs at least one point")
    if not np.isfinite(points).all():
        raise ValueError(f"{name} has NaN or infinite coordinates")
    return points


def _mesh_arrays(mesh: Any, name: str) -> tuple[np.ndarray, np.ndarray]:
    """A :class:`Mesh` or a ``(vertices, faces)`` pair as validated float64 / int64 arrays."""
    if isinstance(mesh, Mesh):
        return mesh.vertices, mesh.faces
    if isinstance(mesh, (tuple, list)) and len(mesh) == 2:
        vertices, faces = validate_arrays(mesh[0], mesh[1], name)
        if vertices.ndim != 2:
            raise ValueError(f"{name}: vertices must be (n, 3), got {vertices.shape}")
        return vertices, faces
    raise TypeError(f"{name} must be a Mesh or a (vertices, faces) pair, got {type(mesh).__name__}")


# --------------------------------------------------------------------------- same connectivity


def vertex_mse(vertices: Any, vertices_rec: Any) -> Any:
    """Vertex-wise mean squared error, eq. (2.3): ``1/|V| Σ_v ||v - v'||²``.

    For meshes of one connectivity and vertex order. ``vertices`` and ``vertices_rec`` are
    ``(..., n, 3)`` (leading batch dimensions broadcast); the result has the batch shape
    (a float for single meshes). numpy arrays and torch tensors both work (torch stays
    differentiable).
    """
    _check_same_vertex_layout(vertices, vertices_rec, "vertex_mse")
    return ((vertices - vertices_rec) ** 2).sum(-1).mean(-1)


def reconstruction_error(vertices: Any, vertices_rec: Any) -> Any:
    """Reconstruction error RecErr, eq. (8.1): the *sum* over vertices of ``||v - v_rec||²``.

    ``(..., n, 3)`` inputs give one value per shape, e.g. ``(T, n, 3) -> (T,)``. The thesis
    reports it (Tables 7.1, 8.x) on meshes normalized into ``[-1, 1]`` beforehand and measured
    on the *irregular* mesh (semi-regular reconstructions projected back, §6.2.4); both are the
    caller's job. Summing instead of averaging makes errors grow with ``|V|`` (§7.2.3), so values
    of different shapes are not comparable. Works on numpy arrays and torch tensors.
    """
    _check_same_vertex_layout(vertices, vertices_rec, "reconstruction_error")
    return ((vertices - vertices_rec) ** 2).sum(-1).sum(-1)


def common_error_split(vertices: Any, vertices_rec: Any) -> tuple[float, float, float]:
    """The mean RecErr (eq. 8.1) over frames ``(T, n, 3)`` of one connectivity, split into the
    part common to all frames and the part that varies: with offsets ``o_t = v'_t - v_t`` and
    their mean ``ō`` over frames, ``mean_t Σ_v |o_tv|² = Σ_v |ō_v|² + mean_t Σ_v |o_tv - ō_v|²``.
    Returns ``(mean, common, varying)``. The common part is a bias no averaging over frames
    removes (a model's systematic error, or a map's); numpy only."""
    _check_same_vertex_layout(vertices, vertices_rec, "common_error_split")
    offsets = np.asarray(vertices_rec, dtype=np.float64) - np.asarray(vertices, dtype=np.float64)
    if offsets.ndim != 3:
        raise ValueError(f"common_error_split takes (T, n, 3) frames, got shape {offsets.shape}")
    mean = float((offsets ** 2).sum(axis=(1, 2)).mean())
    common = float((offsets.mean(axis=0) ** 2).sum())
    return mean, common, mean - common


# --------------------------------------------------------------------------- areas and sampling


def vertex_areas(vertices: Any, faces: Any, normalize: bool = False) -> Any:
    """Per-vertex area: one third of the areas of the incident faces (barycentric rule).

    These are the weights ``α_i`` of the vertex measure in eq. (2.6); ``normalize=True`` scales
    them to sum 1 (a probability measure). Unreferenced vertices get 0. numpy in, numpy out
    (validated, then :func:`meshae.geometry.mesh.vertex_areas`); torch tensors in, a
    differentiable torch tensor out (the same rule in torch ops, for use inside a loss; face
    areas by :func:`meshae.geometry.mesh.triangle_areas`).
    """
    if _is_torch(vertices):
        import torch

        faces_t = torch.as_tensor(faces, dtype=torch.long, device=vertices.device)
        face_area = triangle_areas(vertices[faces_t])
        areas = torch.zeros(vertices.shape[0], dtype=vertices.dtype, device=vertices.device)
        areas = areas.index_add(0, faces_t.reshape(-1), (face_area / 3.0).repeat_interleave(3))
        if normalize:
            _positive_total(float(areas.sum().detach()), "vertex_areas")
            areas = areas / areas.sum()
        return areas
    vertices, faces = validate_arrays(vertices, faces)
    if vertices.ndim != 2:
        raise ValueError(f"vertex_areas: vertices must be (n, 3), got {vertices.shape}")
    areas = barycentric_vertex_areas(vertices, faces)
    if normalize:
        areas = areas / _positive_total(areas.sum(), "vertex_areas")
    return areas


def _positive_total(total: float, what: str) -> float:
    if not total > 0:
        raise ValueError(f"{what}: the mesh has zero total area, so area weights are undefined")
    return total


def sample_surface(
    vertices: Any, faces: Any, n: int, seed: int | None = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``n`` points uniformly distributed over the surface (area-weighted), reproducible by ``seed``.

    Faces are drawn with probability proportional to their area, positions uniformly inside the
    triangle (``trimesh.sample.sample_surface``). Returns ``points (n, 3)``, ``face_ids (n,)`` and
    ``barycentric (n, 3)`` with ``points = Σ_k barycentric[:, k] * vertices[faces[face_ids, k]]``
    — so samples can be re-evaluated on moved vertices of the same connectivity.
    """
    import trimesh

    vertices, faces = validate_arrays(vertices, faces)
    if vertices.ndim != 2:
        raise ValueError(f"sample_surface: vertices must be (n, 3), got {vertices.shape}")
    if int(n) < 1:
        raise ValueError(f"sample_surface: n must be a positive number of samples, got {n}")
    mesh = trimesh.Trimesh(vertices, faces, process=False, validate=False)
    face_area = face_areas(vertices, faces)
    _positive_total(face_area.sum(), "sample_surface")
    points, face_ids, barycentric = trimesh.sample.sample_surface(
        mesh, int(n), face_weight=face_area, return_barycentric=True, seed=seed
    )
    return points, face_ids.astype(np.int64), barycentric


# --------------------------------------------------------------------------- chamfer


def chamfer_distance(points_a: Any, points_b: Any) -> float:
    """Average chamfer distance between two point sets, eq. (2.4) (after [ADMG18]).

    ``1/|S| Σ_{x∈S} min_y ||x-y||² + 1/|S'| Σ_{y∈S'} min_x ||x-y||²`` — squared distances, both
    directions. Nearest neighbours by ``cKDTree`` on all cores.
    """
    points_a = _points(points_a, "points_a")
    points_b = _points(points_b, "points_b")
    dist_ab, _ = cKDTree(points_b).query(points_a, k=1, workers=-1)
    dist_ba, _ = cKDTree(points_a).query(points_b, k=1, workers=-1)
    return float(np.mean(dist_ab**2) + np.mean(dist_ba**2))


def mesh_chamfer_distance(mesh_a: Any, mesh_b: Any, n_samples: int = 10_000, seed: int = 0) -> float:
    """Chamfer distance ``d_C(M, M')`` of eq. (2.4) on ``n_samples`` area-uniform surface samples.

    ``mesh_a`` / ``mesh_b`` are :class:`Mesh` objects or ``(vertices, faces)`` pairs. The two
    meshes are sampled with different streams derived from ``seed``.
    """
    vertices_a, faces_a = _mesh_arrays(mesh_a, "mesh_a")
    vertices_b, faces_b = _mesh_arrays(mesh_b, "mesh_b")
    seed_a, seed_b = np.random.SeedSequence(seed).spawn(2)
    samples_a, _, _ = sample_surface(vertices_a, faces_a, n_samples, seed=np.random.default_rng(seed_a))
    samples_b, _, _ = sample_surface(vertices_b, faces_b, n_samples, seed=np.random.default_rng(seed_b))
    return chamfer_distance(samples_a, samples_b)


# --------------------------------------------------------------------------- Hausdorff


def point_to_surface_distance(
    points: Any, vertices: Any, faces: Any
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact Euclidean distance of each point to a triangle mesh (``igl.point_mesh_squared_distance``).

    Returns ``distances (N,)`` (Euclidean, not squared), ``closest_points (N, 3)`` on the surface
    and ``face_ids (N,)`` of the triangles they lie on. Degenerate triangles count as segments or
    points (libigl); unreferenced vertices are ignored.
    """
    import igl

    points = _points(points, "points")
    vertices, faces = validate_arrays(vertices, faces)
    if vertices.ndim != 2:
        raise ValueError(f"point_to_surface_distance: vertices must be (n, 3), got {vertices.shape}")
    squared, face_ids, closest = igl.point_mesh_squared_distance(
        np.ascontiguousarray(points), np.ascontiguousarray(vertices), np.ascontiguousarray(faces)
    )
    return np.sqrt(np.maximum(squared, 0.0)), face_ids.astype(np.int64), closest


def _one_sided_hausdorff(
    query: np.ndarray,
    vertices: np.ndarray,
    faces: np.ndarray,
    method: str,
    n_samples: int,
    seed: np.random.SeedSequence,
) -> float:
    if method == "surface":
        distances, _, _ = point_to_surface_distance(query, vertices, faces)
    else:
        samples, _, _ = sample_surface(vertices, faces, n_samples, seed=np.random.default_rng(seed))
        # The target's own vertices lie on its surface too: including them makes the sampled
        # distance an upper bound of the exact one that is 0 for identical meshes.
        targets = np.concatenate([samples, vertices[np.unique(faces)]])
        distances, _ = cKDTree(targets).query(query, k=1, workers=-1)
    return float(distances.max())


def hausdorff_distance(
    vertices_a: Any,
    faces_a: Any,
    vertices_b: Any,
    faces_b: Any,
    *,
    method: str = "surface",
    squared: bool = False,
    n_samples: int = 100_000,
    seed: int = 0,
) -> float:
    """Symmetric Hausdorff distance, eq. (2.5): ``max{max_{x∈V} d(x, M'), max_{y∈V'} d(y, M)}``.

    Measured from the *vertices* of each mesh to the other *surface*, as in the thesis.

    Args:
        method: ``"surface"`` — exact point-to-triangle distance (libigl); ``"samples"`` — distance
            to the nearest of ``n_samples`` area-uniform surface samples plus the target's vertices,
            as the thesis defines ``d(x, M)`` (an upper bound of the exact value, converging to it).
        squared: the thesis writes a *squared* distance inside ``d(x, M)``; the usual Hausdorff
            distance is Euclidean. Default ``False`` returns the Euclidean distance; ``True``
            returns its square (the maximum commutes with squaring, so either is exact).
        n_samples, seed: surface samples per mesh for ``method="samples"``.
    """
    if method not in ("surface", "samples"):
        raise ValueError(f"hausdorff_distance: method must be 'surface' or 'samples', got {method!r}")
    vertices_a, faces_a = _mesh_arrays((vertices_a, faces_a), "mesh_a")
    vertices_b, faces_b = _mesh_arrays((vertices_b, faces_b), "mesh_b")
    seed_a, seed_b = np.random.SeedSequence(seed).spawn(2)
    a_to_b = _one_sided_hausdorff(vertices_a, vertices_b, faces_b, method, n_samples, seed_b)
    b_to_a = _one_sided_hausdorff(vertices_b, vertices_a, faces_a, method, n_samples, seed_a)
    distance = max(a_to_b, b_to_a)
    return distance**2 if squared else distance


def remeshing_hausdorff(
    vertices_ir: Any, faces_ir: Any, vertices_sr: Any, faces_sr: Any, *, squared: bool = False, **kwargs: Any
) -> float:
    """Hausdorff distance ``d_H(M_IR, M_SR)`` times ``|V_IR|``, the figure of Table 7.1 (§7.2.3).

    The thesis multiplies by the number of irregular vertices to make it comparable to the
    summed remeshing error (RecErr, eq. (8.1)). It does not say whether its ``d(x, M)`` is
    squared (eq. (2.5) writes a square); pass ``squared=`` accordingly. Further keyword arguments
    go to :func:`hausdorff_distance`.
    """
    vertices_ir, faces_ir = _mesh_arrays((vertices_ir, faces_ir), "irregular mesh")
    return len(vertices_ir) * hausdorff_distance(
        vertices_ir, faces_ir, vertices_sr, faces_sr, squared=squared, **kwargs
    )


# --------------------------------------------------------------------------- optimal transport


def _subsample_measure(points: Any, weights: Any, max_points: int, rng: np.random.Generator):
    """Quantize the measure onto ``max_points`` of its atoms (drawn by weight, seeded).

    The kept atoms are drawn without replacement with probability proportional to their weight;
    every atom then hands its mass to the nearest kept one (its Voronoi cell), so the total mass
    and its spatial distribution are kept. On a sphere this halves the bias of a plain i.i.d.
    draw. Kept atoms are input points, so torch gradients still reach the kept vertices (and the
    cell weights, through the input weights).
    """
    plain_points = points.detach().cpu().double().numpy() if _is_torch(points) else points
    plain_weights = np.asarray(
        weights.detach().cpu().double().numpy() if _is_torch(weights) else weights, dtype=np.float64
    )
    kept = rng.choice(len(plain_weights), size=max_points, replace=False, p=plain_weights / plain_weights.sum())
    _, cell = cKDTree(plain_points[kept]).query(plain_points, k=1, workers=-1)
    if _is_torch(points):
        import torch

        weights_t = torch.as_tensor(weights, dtype=points.dtype, device=points.device)
        cell_t = torch.as_tensor(cell, device=points.device)
        cell_weights = torch.zeros(max_points, dtype=points.dtype, device=points.device)
        cell_weights = cell_weights.index_add(0, cell_t, weights_t)
        return points[torch.as_tensor(kept, device=points.device)], cell_weights
    return points[kept], np.bincount(cell, weights=plain_weights, minlength=max_points)


def _drop_massless(points: Any, weights: Any):
    keep = (weights.detach() if _is_torch(weights) else weights) > 0
    if bool(keep.all()):
        return points, weights
    return points[keep], weights[keep]


def _validate_measure(points: Any, weights: Any, name: str):
    if tuple(points.shape[-1:]) != (3,) or points.ndim != 2 or points.shape[0] == 0:
        raise ValueError(f"{name}: points must have shape (N, 3) with N >= 1, got {tuple(points.shape)}")
    if weights is None:
        n = points.shape[0]
        if _is_torch(points):
            import torch

            return torch.full((n,), 1.0 / n, dtype=points.dtype, device=points.device)
        return np.full(n, 1.0 / n)
    if tuple(weights.shape) != (points.shape[0],):
        raise ValueError(
            f"{name}: weights must have shape ({points.shape[0]},) to match the points, "
            f"got {tuple(weights.shape)}"
        )
    plain = weights.detach() if _is_torch(weights) else weights
    total = float(plain.sum())
    low = float(plain.min())
    if low < 0 or not total > 0 or not np.isfinite(total):
        raise ValueError(f"{name}: weights must be non-negative with a positive finite sum")
    return weights / total


def sinkhorn_ot_points(
    points_a: Any,
    points_b: Any,
    weights_a: Any = None,
    weights_b: Any = None,
    *,
    blur: float = 0.01,
    scaling: float = 0.5,
    max_points: int | None = 5000,
    seed: int = 0,
    backend: str = "tensorized",
    dtype: Any = None,
) -> Any:
    """Debiased Sinkhorn divergence between two weighted point sets, approximating eq. (2.6).

    ``geomloss.SamplesLoss("sinkhorn", p=2, blur, scaling, debias=True)``: cost
    ``C(x, y) = ½||x - y||²``, entropic regularization ``ε = blur²``, ε-scaling annealing factor
    ``scaling`` (closer to 1 is more accurate and slower). Debiasing makes it 0 for identical
    measures; for the quadratic cost a translation by ``t`` costs exactly ``½||t||²``.

    Weights default to uniform and are normalized to sum 1. Without pykeops only
    ``backend="tensorized"`` works and it holds an ``N x M`` cost matrix (memory ``O(N M)``):
    measures with more than ``max_points`` atoms are quantized onto ``max_points`` of them
    (see below); ``max_points=None`` turns that off. numpy inputs give a float; torch inputs give a differentiable 0-d tensor.
    ``dtype`` is the torch dtype of the computation: by default the inputs' for torch and
    ``torch.float32`` for numpy (about twice as fast as float64 here, values agree to ~1e-6
    relative; pass ``torch.float64`` for exactness checks).

    Subsampling: the measure is quantized onto ``max_points`` atoms drawn by weight (seeded),
    each carrying the mass of its Voronoi cell. That adds a positive bias of the order of the
    squared spacing of the kept atoms (unit sphere, 1000 atoms: +0.0025 on a true 0.005 at
    ``blur=0.01``, +0.0007 at ``blur=0.1``) — compare values only at equal ``max_points``, and
    raise it (memory permitting) or the blur when the bias matters.
    """
    import torch
    from geomloss import SamplesLoss

    as_torch = _is_torch(points_a) or _is_torch(points_b)
    if not _is_torch(points_a):
        points_a = _points(points_a, "points_a")
        weights_a = None if weights_a is None else np.asarray(weights_a, dtype=np.float64)
    if not _is_torch(points_b):
        points_b = _points(points_b, "points_b")
        weights_b = None if weights_b is None else np.asarray(weights_b, dtype=np.float64)
    weights_a = _validate_measure(points_a, weights_a, "points_a")
    weights_b = _validate_measure(points_b, weights_b, "points_b")
    # Zero-weight atoms (e.g. unreferenced vertices) carry no mass; geomloss works on log-weights.
    points_a, weights_a = _drop_massless(points_a, weights_a)
    points_b, weights_b = _drop_massless(points_b, weights_b)
    rng_a, rng_b = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
    if max_points is not None and points_a.shape[0] > max_points:
        points_a, weights_a = _subsample_measure(points_a, weights_a, max_points, rng_a)
    if max_points is not None and points_b.shape[0] > max_points:
        points_b, weights_b = _subsample_measure(points_b, weights_b, max_points, rng_b)

    # dtype and device follow the torch points (the one that needs gradients first), if any
    torch_points = [x for x in (points_a, points_b) if _is_torch(x)]
    reference = next((x for x in torch_points if x.requires_grad), torch_points[0] if torch_points else None)
    if dtype is None:
        dtype = reference.dtype if reference is not None else torch.float32
    device = reference.device if reference is not None else torch.device("cpu")
    tensors = [
        torch.as_tensor(x if _is_torch(x) else np.asarray(x)).to(dtype=dtype, device=device)
        for x in (points_a, weights_a, points_b, weights_b)
    ]
    loss = SamplesLoss("sinkhorn", p=2, blur=blur, scaling=scaling, debias=True, backend=backend)
    value = loss(tensors[1], tensors[0], tensors[3], tensors[2])
    return value if as_torch else float(value)


def sinkhorn_ot_distance(
    vertices_a: Any,
    faces_a: Any,
    vertices_b: Any,
    faces_b: Any,
    *,
    blur: float = 0.01,
    scaling: float = 0.5,
    max_points: int | None = 5000,
    seed: int = 0,
    backend: str = "tensorized",
    dtype: Any = None,
) -> Any:
    """OT distance ``d_OT(M, M')`` of eq. (2.6) between two meshes, as a debiased Sinkhorn divergence.

    Each mesh is the measure ``α = Σ_i α_i δ_{v_i}`` on its vertices with ``α_i`` the vertex area
    (one third of the incident face areas, :func:`vertex_areas`) normalized to sum 1. Above
    ``max_points`` vertices the measure is subsampled (area-weighted, seeded; see
    :func:`sinkhorn_ot_points`, which also documents ``blur``, ``scaling``, ``backend`` and ``dtype``).
    Vertices may be torch tensors (areas then stay differentiable too), e.g. inside a loss.
    """
    if not _is_torch(vertices_a):
        vertices_a, faces_a = _mesh_arrays((vertices_a, faces_a), "mesh_a")
    if not _is_torch(vertices_b):
        vertices_b, faces_b = _mesh_arrays((vertices_b, faces_b), "mesh_b")
    weights_a = vertex_areas(vertices_a, faces_a, normalize=True)
    weights_b = vertex_areas(vertices_b, faces_b, normalize=True)
    return sinkhorn_ot_points(
        vertices_a,
        vertices_b,
        weights_a,
        weights_b,
        blur=blur,
        scaling=scaling,
        max_points=max_points,
        seed=seed,
        backend=backend,
        dtype=dtype,
    )
