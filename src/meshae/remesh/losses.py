"""Loss functions for fitting a semi-regular mesh to an irregular one, §6.2.1, eqs. (6.5)–(6.9).

All losses compare point sets sampled from the two surfaces and are differentiable with
respect to the semi-regular (SR) vertex positions:

* :func:`chamfer_loss` — average chamfer distance, eqs. (6.5)–(6.7);
* :class:`GeodesicWeights` + :func:`geodesic_chamfer_loss` — the chamfer distance whose
  IR→SR term is down-weighted by ``t_geod / max(t_geod, d_geod(x, x_IR,proj))``, eq. (6.8);
* :func:`boundary_chamfer_loss` — chamfer distance between boundary samples, eq. (6.9);
* :class:`SinkhornLoss` — the debiased Sinkhorn divergence (geomloss, [FSV+19]) between
  area-weighted measures of the two surfaces, §6.2.1 "Optimal Transport".

Nearest neighbours are searched with ``scipy.spatial.cKDTree`` on *detached* positions; the
loss is then the differentiable squared distance to the neighbours found. The minimum in
(6.6)/(6.7) is piecewise that same expression, so the gradient is the one of the exact
chamfer distance, while memory stays ``O(N)`` instead of the ``O(N M)`` of all pairs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from scipy.spatial import cKDTree

from meshae.geometry.mesh import triangle_areas

__all__ = [
    "sample_surface_points",
    "sample_edge_points",
    "nearest_squared_distances",
    "chamfer_loss",
    "GeodesicWeights",
    "geodesic_chamfer_loss",
    "boundary_chamfer_loss",
    "SinkhornLoss",
    "NonFiniteGeometry",
]


class NonFiniteGeometry(ValueError):
    """Positions overflowed (areas or lengths are inf/NaN): a diverged optimization step."""


def sample_surface_points(
    vertices: torch.Tensor, faces: torch.Tensor, n: int, generator: torch.Generator | None = None
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """``n`` area-uniform samples of a triangle mesh, differentiable in ``vertices``.

    Faces are drawn with probability proportional to their (detached) area, positions uniformly
    inside each triangle (``u = 1 - sqrt(r1)``, ``v = sqrt(r1)(1 - r2)``, ``w = sqrt(r1) r2``),
    as PyTorch3D's ``sample_points_from_meshes`` does. Written here because the samples must stay
    differentiable with respect to torch vertices (trimesh samples numpy arrays).
    Returns ``points (n, 3)``, ``face_ids (n,)``, ``barycentric (n, 3)``.
    """
    corners = vertices[faces]
    with torch.no_grad():
        areas = triangle_areas(corners)
        if not torch.isfinite(areas).all():
            raise NonFiniteGeometry("sample_surface_points: face areas are not finite")
        if float(areas.sum()) <= 0:
            raise ValueError("sample_surface_points: the mesh has zero total area")
        face_ids = torch.multinomial(areas.cpu(), n, replacement=True, generator=generator).to(vertices.device)
        r1, r2 = torch.rand(2, n, 1, generator=generator, dtype=vertices.dtype, device="cpu").to(vertices.device)
        root = r1.sqrt()
        barycentric = torch.cat([1.0 - root, root * (1.0 - r2), root * r2], dim=1)
    points = (corners[face_ids] * barycentric[:, :, None]).sum(1)
    return points, face_ids, barycentric


def sample_edge_points(
    vertices: torch.Tensor, edges: torch.Tensor, n: int, generator: torch.Generator | None = None
) -> torch.Tensor:
    """``n`` length-uniform samples on a set of edges ``(B, 2)`` (e.g. the boundary), differentiable."""
    ends = vertices[edges]
    with torch.no_grad():
        lengths = (ends[:, 1] - ends[:, 0]).norm(dim=-1)
        if not torch.isfinite(lengths).all():
            raise NonFiniteGeometry("sample_edge_points: edge lengths are not finite")
        if float(lengths.sum()) <= 0:
            raise ValueError("sample_edge_points: the edges have zero total length")
        edge_ids = torch.multinomial(lengths.cpu(), n, replacement=True, generator=generator).to(vertices.device)
        t = torch.rand(n, 1, generator=generator, dtype=vertices.dtype, device="cpu").to(vertices.device)
    return ends[edge_ids, 0] * (1.0 - t) + ends[edge_ids, 1] * t


def nearest_squared_distances(
    query: torch.Tensor,
    reference: torch.Tensor,
    reference_tree: cKDTree | None = None,
    method: str = "auto",
    chunk: int = 4096,
) -> tuple[torch.Tensor, torch.Tensor]:
    """For every query point the squared distance to its nearest reference point and its index.

    The search runs on detached positions: with a KD-tree (``method="kdtree"``; a prebuilt
    ``reference_tree`` may be passed when the reference is fixed) or with ``torch.cdist`` over
    chunks of ``chunk`` query points (``"cdist"``, memory ``chunk x M``; the default for CUDA
    tensors, which then never leave the GPU). The returned distance ``||q - r_nn(q)||²`` is
    differentiable in both ``query`` and ``reference``.
    """
    if method not in ("auto", "kdtree", "cdist"):
        raise ValueError(f"nearest_squared_distances: method must be auto|kdtree|cdist, got {method!r}")
    use_cdist = method == "cdist" or (method == "auto" and query.is_cuda and reference_tree is None)
    if use_cdist:
        with torch.no_grad():
            detached = reference.detach()
            index = torch.cat([
                torch.cdist(block, detached).argmin(dim=1) for block in query.detach().split(chunk)
            ])
    else:
        # a tree per call is built for a few thousand points: unbalanced, uncompacted trees build
        # faster, and one worker beats scipy's thread pool below ~20k queries (measured: 4.3 vs 5.7 ms
        # for 5k x 5k on this 2-core machine)
        tree = reference_tree if reference_tree is not None else cKDTree(
            reference.detach().cpu().numpy(), balanced_tree=False, compact_nodes=False)
        _, found = tree.query(query.detach().cpu().numpy(), k=1, workers=1 if len(query) < 20_000 else -1)
        index = torch.as_tensor(found, dtype=torch.long, device=query.device)
    return ((query - reference[index]) ** 2).sum(-1), index


def chamfer_loss(
    points_ir: torch.Tensor,
    points_sr: torch.Tensor,
    tree_ir: cKDTree | None = None,
    weights_ir: torch.Tensor | None = None,
    reference_ir: torch.Tensor | None = None,
) -> torch.Tensor:
    """Average chamfer distance, eqs. (6.5)–(6.7)::

        d_C = 1/|S_IR| Σ_{x∈S_IR} min_{y∈S_SR} ||x-y||²  +  1/|S_SR| Σ_{y∈S_SR} min_{x∈S'_IR} ||x-y||²

    ``weights_ir`` (optional, ``(|S_IR|,)``) multiplies the terms of the first sum, which is how
    (6.8) regularizes it; ``tree_ir`` is a KD-tree of the points the second sum searches.
    ``reference_ir`` (``S'_IR``, default ``S_IR``): other irregular samples for the second sum —
    surface samples when ``S_IR`` are the irregular vertices, whose nearest-vertex distance would
    pull the SR surface into dimples at the vertices of large irregular faces.
    """
    ir_to_sr, _ = nearest_squared_distances(points_ir, points_sr)
    sr_to_ir, _ = nearest_squared_distances(points_sr, points_ir if reference_ir is None else reference_ir, tree_ir)
    if weights_ir is not None:
        ir_to_sr = ir_to_sr * weights_ir
    return ir_to_sr.mean() + sr_to_ir.mean()


def boundary_chamfer_loss(boundary_points_ir: torch.Tensor, boundary_points_sr: torch.Tensor) -> torch.Tensor:
    """Boundary loss, eq. (6.9): ``d_B = d_C(S_∂M_IR, S_∂M_SR)``, the chamfer distance of boundary samples."""
    return chamfer_loss(boundary_points_ir, boundary_points_sr)


@dataclass
class GeodesicWeights:
    """Geodesic regularization factors of eq. (6.8), precomputed on the irregular mesh.

    For an irregular sample ``x`` whose nearest SR sample is ``y``, ``x_IR,proj`` is the closest
    irregular point to ``y``; the IR→SR chamfer term of ``x`` is multiplied by
    ``t_geod / max(t_geod, d_geod(x, x_IR,proj))`` (1 if ``x`` was matched to "its own" part of
    the SR surface, < 1 if the match jumped across, e.g. from an ear to a shoulder).

    Geodesic distances between *all* pairs of irregular vertices would need ``|V|²`` memory
    (1.8e9 entries for the elephant), so they are taken from ``m`` landmarks instead
    (farthest-point sampled): ``d_geod(x, z) ≈ D[ℓ(x), z]`` with ``ℓ(x)`` the landmark whose
    geodesic Voronoi cell holds ``x``'s closest vertex and ``D`` the ``(m, |V|)`` heat-method
    distances (potpourri3d). The error is at most the cell radius, small against ``t_geod``;
    memory is ``m |V|`` floats (43 MB for the elephant with m = 256) and ``x_IR,proj`` is
    approximated by the nearest irregular vertex of ``y``.

    Attributes:
        landmark_distances: ``(m, n_ir)`` float32 geodesic distances from each landmark.
        vertex_landmark: ``(n_ir,)`` index of the landmark cell of each vertex.
        vertex_tree: KD-tree of the irregular vertices.
        threshold: ``t_geod``.
    """

    landmark_distances: np.ndarray
    vertex_landmark: np.ndarray
    vertex_tree: cKDTree
    threshold: float

    @classmethod
    def build(
        cls, vertices: np.ndarray, faces: np.ndarray, threshold: float, n_landmarks: int = 256, seed: int = 0
    ) -> "GeodesicWeights":
        """Heat-method distances from ``n_landmarks`` farthest-point landmarks (potpourri3d)."""
        from meshae.geometry.geodesics import GeodesicSolver

        if threshold <= 0:
            raise ValueError(f"GeodesicWeights: t_geod must be positive, got {threshold}")
        vertices = np.asarray(vertices, dtype=np.float64)
        referenced = np.unique(np.asarray(faces))
        landmarks = referenced[_farthest_points(vertices[referenced], min(n_landmarks, len(referenced)), seed)]
        distances = GeodesicSolver(vertices, np.asarray(faces, dtype=np.int64)).pairwise(landmarks)
        # unreachable vertices (other components) are "infinitely" far: their factor tends to 0
        distances = np.where(np.isfinite(distances), distances, 1e30).astype(np.float32)
        return cls(distances, np.argmin(distances, axis=0), cKDTree(vertices), float(threshold))

    def factors(self, ir_vertex_of_sample: np.ndarray, matched_sr_points: np.ndarray) -> np.ndarray:
        """Weights ``t / max(t, d_geod(x, x_IR,proj))`` for samples with closest IR vertex ids and SR matches."""
        _, projected_vertex = self.vertex_tree.query(matched_sr_points, k=1, workers=-1)
        geodesic = self.landmark_distances[self.vertex_landmark[ir_vertex_of_sample], projected_vertex]
        return self.threshold / np.maximum(self.threshold, geodesic)


def geodesic_chamfer_loss(
    points_ir: torch.Tensor,
    ir_vertex_of_sample: np.ndarray,
    points_sr: torch.Tensor,
    weights: GeodesicWeights,
    tree_ir: cKDTree | None = None,
    reference_ir: torch.Tensor | None = None,
) -> torch.Tensor:
    """Chamfer distance weighted by geodesic distance, eq. (6.8).

    ``ir_vertex_of_sample`` is the closest irregular vertex of every irregular sample (e.g. the
    corner with the largest barycentric coordinate). The factors are computed from the current,
    detached matching each call and are constants for the gradient, as in (6.8). ``reference_ir``
    as in :func:`chamfer_loss`.
    """
    ir_to_sr, matched = nearest_squared_distances(points_ir, points_sr)
    factors = weights.factors(ir_vertex_of_sample, points_sr.detach().cpu().numpy()[matched.cpu().numpy()])
    factors = torch.as_tensor(factors, dtype=points_ir.dtype, device=points_ir.device)
    sr_to_ir, _ = nearest_squared_distances(points_sr, points_ir if reference_ir is None else reference_ir, tree_ir)
    return (factors * ir_to_sr).mean() + sr_to_ir.mean()


def _farthest_points(points: np.ndarray, m: int, seed: int) -> np.ndarray:
    """Indices of ``m`` farthest-point samples (Euclidean), starting from a seeded random point."""
    rng = np.random.default_rng(seed)
    chosen = np.empty(m, dtype=np.int64)
    chosen[0] = rng.integers(len(points))
    distance = np.linalg.norm(points - points[chosen[0]], axis=1)
    for k in range(1, m):  # m landmarks, each step vectorized over all points
        chosen[k] = int(np.argmax(distance))
        distance = np.minimum(distance, np.linalg.norm(points - points[chosen[k]], axis=1))
    return chosen


class SinkhornLoss:
    """Debiased Sinkhorn divergence between two area-weighted surface measures (§6.2.1, [FSV+19]).

    geomloss's ``SamplesLoss("sinkhorn", p=2, blur, scaling, debias=True)``: cost ½||x-y||²,
    entropic blur ``ε = blur²``, ε-scaling factor ``scaling``. For a fitting loop the measures
    are *resampled every step*: ``n_points`` area-uniform samples per surface with uniform
    weights, an unbiased stand-in for the area-weighted vertex measures (each point then
    carries the area it represents).

    Backends: ``"numba"`` (:mod:`meshae.remesh.sinkhorn`, the same algorithm with fused CPU
    kernels, ~10x faster than geomloss's tensorized backend on 3,000 points), ``"tensorized"``
    (geomloss, the choice on CUDA), ``"online"`` (geomloss with KeOps). ``"auto"`` takes numba
    for CPU tensors and geomloss's tensorized (online with pykeops) backend for CUDA ones.
    """

    BACKENDS = ("auto", "numba", "tensorized", "online")

    def __init__(self, blur: float = 0.01, scaling: float = 0.5, backend: str = "auto"):
        if backend not in self.BACKENDS:
            raise ValueError(f"SinkhornLoss: backend must be one of {self.BACKENDS}, got {backend!r}")
        self.blur, self.scaling, self.backend = float(blur), float(scaling), backend
        self._geomloss: dict[str, Any] = {}

    def _backend_for(self, points: torch.Tensor) -> str:
        if self.backend != "auto":
            return self.backend
        if not points.is_cuda:
            return "numba"
        try:
            import pykeops  # noqa: F401

            return "online"
        except ImportError:
            return "tensorized"

    def __call__(
        self,
        points_a: torch.Tensor,
        points_b: torch.Tensor,
        weights_a: torch.Tensor | None = None,
        weights_b: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """Divergence between ``Σ a_i δ_{x_i}`` and ``Σ b_j δ_{y_j}`` (uniform weights by default);
        with the numba backend, differentiable in ``points_a`` only (the fitted surface)."""
        backend = self._backend_for(points_a)
        if backend == "numba":
            from meshae.remesh.sinkhorn import sinkhorn_divergence

            if weights_a is not None or weights_b is not None:
                raise ValueError("SinkhornLoss: the numba backend takes uniform weights only")
            return sinkhorn_divergence(points_a, points_b.detach(), self.blur, self.scaling)
        if backend not in self._geomloss:
            from geomloss import SamplesLoss

            self._geomloss[backend] = SamplesLoss("sinkhorn", p=2, blur=self.blur, scaling=self.scaling,
                                                  debias=True, backend=backend)
        if weights_a is None:
            weights_a = torch.full((points_a.shape[0],), 1.0 / points_a.shape[0], dtype=points_a.dtype, device=points_a.device)
        if weights_b is None:
            weights_b = torch.full((points_b.shape[0],), 1.0 / points_b.shape[0], dtype=points_b.dtype, device=points_b.device)
        return self._geomloss[backend](weights_a / weights_a.sum(), points_a, weights_b / weights_b.sum(), points_b)
