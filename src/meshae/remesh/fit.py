"""Fitting a subdivided mesh to the irregular mesh, §6.2.3, eqs. (6.4) and (6.14)–(6.18).

The vertex positions of the semi-regular mesh are ``V* = V - ζ*`` (6.4), where the offsets

    ζ* = argmin_ζ  d(M_IR, M_SR) + ω_B d_B + ω_E r_E + ω_L r_L + ω_N r_N        (6.14)–(6.18)

are found by stochastic gradient descent with momentum (``torch.optim.SGD``), as the thesis
does. ``d`` is one of the losses of §6.2.1 (:mod:`meshae.remesh.losses`): ``"chamfer"``
(6.5–6.7), ``"geodesic_chamfer"`` (6.8) or ``"ot"`` (debiased Sinkhorn); the regularizers are
those of §6.2.2 (:mod:`meshae.remesh.regularizers`). Samples are redrawn every step, which
makes the descent stochastic.

Stopping: after ``iterations`` steps, or earlier when the exponentially smoothed objective has
not improved by a relative ``min_improvement`` for ``patience`` steps (plateau). A step with a
non-finite loss or gradient is undone, the momentum reset and the learning rate halved; after
``max_nonfinite`` such steps the fit stops and returns the last finite positions.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field, fields
from typing import Any, Mapping

import numpy as np
import torch

from meshae.geometry.metrics import sample_surface
from meshae.geometry.topology import boundary_edges
from meshae.remesh import losses as L
from meshae.remesh import regularizers as R
from meshae.remesh.progress import FitProgress  # progress-only
from meshae.remesh.subdivide import SemiRegularMesh

__all__ = ["FitConfig", "FitTarget", "FitResult", "fit_vertices", "fit_semiregular", "LOSSES"]

LOSSES = ("chamfer", "geodesic_chamfer", "ot")
IR_SAMPLES = ("surface", "vertices")


@dataclass(frozen=True)
class FitConfig:
    """Hyperparameters of one fitting stage (one refinement level).

    Defaults are the regularized chamfer stage of Fig. 7.10 (ω_E = 1, ω_L = 0.1, ω_N = 0.001);
    ``lr`` and ``momentum`` follow the PyTorch3D sphere-fitting setup the thesis builds on.
    """

    loss: str = "chamfer"
    iterations: int = 500
    lr: float = 1.0
    momentum: float = 0.9
    w_edge: float = 1.0
    w_laplacian: float = 0.1
    w_normal: float = 0.001
    w_boundary: float = 0.0
    edge_target_length: float = 0.0
    n_samples: int = 5000  # chamfer: surface samples per mesh and step
    # chamfer: the irregular samples of the IR -> SR sum are area-uniform surface points ("surface",
    # (6.5)) or the irregular vertices ("vertices"; the SR -> IR sum keeps surface samples): Table
    # 7.1's error sums over vertices, so this weights the fit as the error does (dense regions such
    # as ears and hooves count by their vertices)
    ir_samples: str = "surface"
    n_boundary_samples: int = 1000
    t_geod: float = 0.2  # eq. (6.8) threshold, in the fitting coordinates ([-1, 1] in the pipeline)
    n_landmarks: int = 256
    ot_points: int = 1000  # OT: surface samples per mesh and step
    ot_blur: float = 0.01
    ot_scaling: float = 0.5
    ot_backend: str = "auto"  # meshae.remesh.losses.SinkhornLoss: numba on CPU, geomloss on CUDA
    patience: int = 150
    min_improvement: float = 1e-3
    smoothing: float = 0.05
    max_nonfinite: int = 5
    seed: int = 0
    device: str = "cpu"
    torch_threads: int | None = None  # CPU threads for this fit (1 is fastest on a busy 2-core box)

    def __post_init__(self) -> None:
        if self.loss not in LOSSES:
            raise ValueError(f"FitConfig.loss must be one of {LOSSES}, got {self.loss!r}")
        if self.ir_samples not in IR_SAMPLES:
            raise ValueError(f"FitConfig.ir_samples must be one of {IR_SAMPLES}, got {self.ir_samples!r}")
        for name in ("iterations", "n_samples", "ot_points", "n_boundary_samples", "patience"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"FitConfig.{name} must be a positive integer, got {getattr(self, name)}")
        for name in ("w_edge", "w_laplacian", "w_normal", "w_boundary"):
            if getattr(self, name) < 0:
                raise ValueError(f"FitConfig.{name} must be >= 0, got {getattr(self, name)}")
        if not self.lr > 0 or not 0 <= self.momentum < 1:
            raise ValueError(f"FitConfig: need lr > 0 and 0 <= momentum < 1, got {self.lr}, {self.momentum}")

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> "FitConfig":
        """Build from a (Hydra/OmegaConf or plain) mapping; unknown keys are an error."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"FitConfig: unknown settings {unknown}; known: {sorted(known)}")
        return cls(**dict(values))

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class FitTarget:
    """The irregular mesh as a fitting target: a pool of surface (and boundary) samples.

    The pool is drawn once (area-uniform, seeded, ``meshae.geometry.metrics.sample_surface``);
    each step takes a fresh random subset of it, which is as good as resampling the surface for
    pool sizes well above the per-step count. Geodesic weights (6.8) are built on first use.
    """

    def __init__(self, vertices: np.ndarray, faces: np.ndarray, pool_size: int = 200_000, seed: int = 0):
        self.vertices = np.asarray(vertices, dtype=np.float64)
        self.faces = np.asarray(faces, dtype=np.int64)
        points, face_ids, barycentric = sample_surface(self.vertices, self.faces, pool_size, seed=seed)
        self.pool = points
        self.pool_vertex = self.faces[face_ids, np.argmax(barycentric, axis=1)]
        self.used_vertices = np.unique(self.faces)  # the vertex samples of ``ir_samples="vertices"``
        self.boundary_edges = boundary_edges(self.faces)
        if len(self.boundary_edges):
            ends = self.vertices[self.boundary_edges]
            lengths = np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1)
            rng = np.random.default_rng(seed + 1)
            edge = rng.choice(len(lengths), size=pool_size // 4, p=lengths / lengths.sum())
            t = rng.random((len(edge), 1))
            self.boundary_pool = ends[edge, 0] * (1 - t) + ends[edge, 1] * t
        else:
            self.boundary_pool = np.zeros((0, 3))
        self._geodesic: dict[tuple[float, int], L.GeodesicWeights] = {}

    def geodesic_weights(self, threshold: float, n_landmarks: int) -> L.GeodesicWeights:
        key = (float(threshold), int(n_landmarks))
        if key not in self._geodesic:
            self._geodesic[key] = L.GeodesicWeights.build(self.vertices, self.faces, threshold, n_landmarks)
        return self._geodesic[key]


@dataclass
class FitResult:
    """Fitted positions ``V* = V - ζ*`` and the loss history (one entry per step)."""

    vertices: np.ndarray
    history: dict[str, np.ndarray]
    iterations: int
    stop_reason: str
    seconds: float
    config: dict[str, Any] = field(default_factory=dict)


def fit_vertices(
    vertices: np.ndarray, faces: np.ndarray, target: FitTarget, config: FitConfig
) -> FitResult:
    """Optimize offsets ζ of ``vertices`` (fixed ``faces``) against ``target``, eqs. (6.14)–(6.18)."""
    import numba

    from meshae.remesh.sinkhorn import set_threads

    previous_threads, previous_numba = torch.get_num_threads(), numba.get_num_threads()
    if config.torch_threads:
        torch.set_num_threads(int(config.torch_threads))
        set_threads(config.torch_threads)  # the OT kernels of the numba backend
    try:
        return _fit(vertices, faces, target, config)
    finally:
        torch.set_num_threads(previous_threads)
        numba.set_num_threads(previous_numba)


def _fit(vertices: np.ndarray, faces: np.ndarray, target: FitTarget, config: FitConfig) -> FitResult:
    vertices = np.asarray(vertices, dtype=np.float64)
    if not np.isfinite(vertices).all():
        raise ValueError("fit_vertices: initial vertex positions contain NaN or infinite values")
    device = torch.device(config.device)
    dtype = torch.float32
    generator = torch.Generator().manual_seed(config.seed)
    rng = np.random.default_rng(config.seed)
    topology = R.mesh_topology(faces, len(vertices), device)
    sr_boundary = torch.as_tensor(boundary_edges(np.asarray(faces)), dtype=torch.long, device=device)
    use_boundary = config.w_boundary > 0
    if use_boundary and (len(target.boundary_pool) == 0 or len(sr_boundary) == 0):
        raise ValueError(
            "fit_vertices: the boundary loss (6.9) needs boundaries on both meshes; "
            f"irregular has {len(target.boundary_edges)} boundary edges, semi-regular has {len(sr_boundary)}"
        )
    geodesic = target.geodesic_weights(config.t_geod, config.n_landmarks) if config.loss == "geodesic_chamfer" else None
    sinkhorn = L.SinkhornLoss(config.ot_blur, config.ot_scaling, config.ot_backend) if config.loss == "ot" else None
    pool = torch.as_tensor(target.pool, dtype=dtype, device=device)
    vertex_pool = torch.as_tensor(target.vertices[target.used_vertices], dtype=dtype, device=device)
    boundary_pool = torch.as_tensor(target.boundary_pool, dtype=dtype, device=device)

    start = torch.as_tensor(vertices, dtype=dtype, device=device)
    offsets = torch.zeros_like(start, requires_grad=True)  # ζ of eq. (6.4)
    optimizer = torch.optim.SGD([offsets], lr=config.lr, momentum=config.momentum)
    names = ["total", "distance", "boundary", "edge", "laplacian", "normal"]
    history: dict[str, list[float]] = {name: [] for name in names}
    last_good = offsets.detach().clone()
    best_smoothed, smoothed, since_best, nonfinite = np.inf, None, 0, 0
    stop_reason, step = "iterations", 0
    began = time.perf_counter()
    progress = FitProgress(config.loss, len(vertices), config.iterations)  # progress-only

    def subset(points: torch.Tensor, n: int) -> tuple[torch.Tensor, np.ndarray]:
        index = rng.integers(0, points.shape[0], size=n)
        return points[torch.as_tensor(index, device=device)], index

    def undo_step() -> bool:
        """Restore the last finite offsets, reset momentum, halve lr; True when giving up."""
        nonlocal optimizer, nonfinite
        nonfinite += 1
        with torch.no_grad():
            offsets.copy_(last_good)
        optimizer = torch.optim.SGD([offsets], lr=optimizer.param_groups[0]["lr"] / 2, momentum=config.momentum)
        return nonfinite >= config.max_nonfinite

    for step in range(1, config.iterations + 1):
        progress(step, history["total"])  # progress-only
        optimizer.zero_grad(set_to_none=True)
        current = start - offsets
        if not torch.isfinite(current).all():
            if undo_step():
                stop_reason = "non-finite loss"
                break
            continue
        try:
            terms = _objective(current, topology, sr_boundary, pool, vertex_pool, boundary_pool, target, config,
                               geodesic, sinkhorn, generator, subset)
        except L.NonFiniteGeometry:
            if undo_step():
                stop_reason = "non-finite loss"
                break
            continue
        total = sum(terms.values())
        total.backward()
        value = float(total.detach())
        if not (np.isfinite(value) and torch.isfinite(offsets.grad).all()):
            if undo_step():
                stop_reason = "non-finite loss"
                break
            continue
        last_good = offsets.detach().clone()
        optimizer.step()
        history["total"].append(value)
        for name in names[1:]:
            history[name].append(float(terms[name].detach()) if name in terms else 0.0)
        smoothed = value if smoothed is None else (1 - config.smoothing) * smoothed + config.smoothing * value
        if smoothed < best_smoothed * (1 - config.min_improvement):
            best_smoothed, since_best = smoothed, 0
        else:
            since_best += 1
            if since_best >= config.patience:
                stop_reason = "plateau"
                break
    progress.done(len(history["total"]), stop_reason, history["total"])  # progress-only
    with torch.no_grad():
        fitted = (start - last_good if stop_reason == "non-finite loss" else start - offsets).cpu().numpy()
    return FitResult(
        vertices=fitted.astype(np.float64),
        history={name: np.asarray(values) for name, values in history.items()},
        iterations=len(history["total"]),
        stop_reason=stop_reason,
        seconds=time.perf_counter() - began,
        config=config.to_dict(),
    )


def _objective(current, topology, sr_boundary, pool, vertex_pool, boundary_pool, target, config, geodesic, sinkhorn,
               generator, subset):
    """The weighted terms of eqs. (6.14)–(6.18) at the current positions (one stochastic sample)."""
    if config.loss == "ot":
        sr_points, _, _ = L.sample_surface_points(current, topology.faces, config.ot_points, generator)
        ir_points, _ = subset(pool, config.ot_points)
        distance = sinkhorn(sr_points, ir_points)
    else:
        sr_points, _, _ = L.sample_surface_points(current, topology.faces, config.n_samples, generator)
        surface_points, index = subset(pool, config.n_samples)
        if config.ir_samples == "vertices":  # vertices for the IR -> SR sum, surface samples for the other
            ir_points, vertex_index = subset(vertex_pool, config.n_samples)
            ir_vertex, reference = target.used_vertices[vertex_index], surface_points
        else:
            ir_points, ir_vertex, reference = surface_points, target.pool_vertex[index], None
        if geodesic is not None:
            distance = L.geodesic_chamfer_loss(ir_points, ir_vertex, sr_points, geodesic, reference_ir=reference)
        else:
            distance = L.chamfer_loss(ir_points, sr_points, reference_ir=reference)
    terms = {"distance": distance}
    if config.w_boundary > 0:
        sr_boundary_points = L.sample_edge_points(current, sr_boundary, config.n_boundary_samples, generator)
        ir_boundary_points, _ = subset(boundary_pool, config.n_boundary_samples)
        terms["boundary"] = config.w_boundary * L.boundary_chamfer_loss(ir_boundary_points, sr_boundary_points)
    if config.w_edge:
        terms["edge"] = config.w_edge * R.edge_length_loss(current, topology, config.edge_target_length)
    if config.w_laplacian:
        terms["laplacian"] = config.w_laplacian * R.laplacian_loss(current, topology)
    if config.w_normal:
        terms["normal"] = config.w_normal * R.normal_consistency_loss(current, topology)
    return terms


def fit_semiregular(sr: SemiRegularMesh, target: FitTarget, config: FitConfig) -> tuple[SemiRegularMesh, FitResult]:
    """Fit a :class:`SemiRegularMesh` at its current level; returns the fitted mesh and the fit record."""
    result = fit_vertices(sr.vertices, sr.faces, target, config)
    return sr.with_vertices(result.vertices), result
