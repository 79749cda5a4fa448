"""The semi-regular remeshing pipeline, §7.2: coarsen → subdivide + fit (level 3, level 4) → project.

For one irregular mesh (a template of a sequence, §6.2.4):

0. the mesh is normalized into [-1, 1] (bounding box centred, largest extent 2) so that all
   thresholds and learning rates are in the same units for every shape; results are mapped back;
1. coarsening to ``k*`` base faces (§6.1, :func:`meshae.remesh.coarsen.coarsen`);
2. (i) 1-to-4 midpoint subdivision to level 3 and fitting with the regularized chamfer
   distance; (ii) one more subdivision to level 4 and fitting with the regularized OT loss
   (:mod:`meshae.remesh.fit`; the stages and their weights come from the config, Fig. 7.10);
3. (iii) projection of the SR vertices onto the irregular surface (:mod:`meshae.remesh.project`)
   and the barycentric parametrization in both directions (:mod:`meshae.remesh.parametrize`).

Multi-part and open meshes (issue 11): every SR vertex belongs to one *part* (a connected
component of the input and the base component it was coarsened into, :class:`PartLabels`);
the final projection and both parametrization directions stay within the part, so no SR vertex
lands on another part and no input vertex is explained by another part's SR surface. After the
projection a post-check (:func:`check_surface`) counts zero-area SR faces and faces with NaN
normals; they are repaired (tangential smoothing of their vertices and re-projection, within the
part) or, with ``degenerate: fail``, refused, and either way reported (never silently). With
``unfitted_guard`` the fitted SR mesh of a part is replaced by the plain subdivision of its
base mesh (projected alike) where that lies closer to the input (sum of squared distances of
the input vertices to the SR surface, the template's RecErr), so that fitting never makes a
part worse than not fitting; each replacement is a warning. Per-part topology of input and
base mesh (vertices, faces, boundary loops, Euler characteristic) is recorded and a change
warned about: the coarsener guards the topology only below ``k_nm`` faces (§6.1).

Results are cached on disk under a content key (irregular mesh bytes + resolved config + code
version) as an npz (:func:`save_remeshing` / :func:`load_remeshing`, atomic writes).
:func:`remesh_sequence` remeshes the template frame of a :class:`MeshSequence` and transfers the
SR mesh to every frame through the parametrization.
"""

from __future__ import annotations

import hashlib
import json
import logging
import time
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from meshae.errors import MeshDataError
from meshae.geometry.mesh import Mesh
from meshae.geometry.normalize import NormalizationParams, normalize_to_unit_cube
from meshae.geometry.topology import adjacency_matrix, boundary_edges, boundary_loops, connected_components, euler_characteristic
from meshae.paths import cache_dir
from meshae.remesh.fit import FitConfig, FitTarget, fit_semiregular
from meshae.remesh.parametrize import BarycentricMap, Parametrization, parametrize, transfer_to_frames
from meshae.remesh.progress import Unlogged, log  # progress-only
from meshae.remesh.project import project_to_surface
from meshae.remesh.subdivide import SemiRegularMesh, check_semiregular, subdivide
from meshae.utils.atomic import atomic_path
from meshae.utils.cache import NpzCache, content_hash

__all__ = [
    "CoarsenSettings",
    "RemeshConfig",
    "DEFAULT_STAGES",
    "PartLabels",
    "SurfaceCheck",
    "check_surface",
    "part_topology",
    "unfitted_remeshing",
    "RemeshResult",
    "SequenceRemeshing",
    "remesh_mesh",
    "remesh_sequence",
    "save_remeshing",
    "load_remeshing",
    "remeshing_key",
    "code_version",
]

FORMAT_VERSION = 1
ZERO_AREA_RTOL = 1e-6  # a face with less than this fraction of the mean SR face area counts as zero-area
DEGENERATE_MODES = ("repair", "fail")
_log = logging.getLogger("meshae.remesh")
_SR_FIELDS = ("base_vertices", "base_faces", "vertices", "faces", "face_base", "patch_vertices", "vertex_level")


@dataclass(frozen=True)
class CoarsenSettings:
    """Arguments of :func:`meshae.remesh.coarsen.coarsen` (§6.1): ``k*``, ``λ_E``, ``λ_F``, ``k_nm``."""

    target_faces: int = 115
    edge_weight: float = 0.0
    area_weight: float = 0.0
    manifold_guard_faces: int | None = None  # k_nm; None: the coarsener's default (10 k*)
    preserve_boundary: bool = True


# The code defaults of RemeshConfig are conf/remesh/default.yaml, which is the source of truth
# (tests/remesh/test_remesh_tool.py checks that they agree): change both together.
DEFAULT_STAGES: tuple[FitConfig, ...] = (
    FitConfig(loss="chamfer", iterations=500, lr=1.0, momentum=0.9, n_samples=5000,
              w_edge=0.1, w_laplacian=0.01, w_normal=0.001, w_boundary=0.0, patience=150, torch_threads=1, device="cpu"),
    FitConfig(loss="ot", iterations=60, lr=1.0, momentum=0.9, ot_points=1000, ot_blur=0.01, ot_scaling=0.5,
              w_edge=1e-4, w_laplacian=0.01, w_normal=0.001, w_boundary=0.0, patience=150, torch_threads=1, device="cpu"),
)


@dataclass(frozen=True)
class RemeshConfig:
    """A resolved remeshing configuration (what ``conf/remesh/*.yaml`` holds).

    Attributes:
        coarsen: coarsening settings.
        start_level: level of the first subdivision (3 in the thesis).
        stages: fitting stages in order (thesis: chamfer at level 3, OT at level 4).
        stage_levels: the level of each stage, non-decreasing from ``start_level`` in steps of 0
            or 1 (a repeated level is a second stage on the same mesh, e.g. a polish after OT);
            ``None``: consecutive, ``stages[k]`` at ``start_level + k``.
        project: project the final SR vertices onto the irregular surface (§7.2 iii), each onto
            its own part.
        degenerate: what to do with zero-area SR faces or NaN normals after the projection:
            ``"repair"`` (smooth their vertices tangentially and re-project, with a warning) or
            ``"fail"`` (raise :class:`MeshDataError`).
        unfitted_guard: per part, keep the plain subdivision of the base mesh (projected alike)
            where it lies closer to the input than the fitted SR mesh (with a warning).
        stage_guard: per part, undo a fitting stage after the first where its result (projected)
            lies farther from the input than the stage's start (logged in the diagnostics): a
            later stage never makes the template worse (e.g. OT or a polish on a thin tail).
        normalize: fit in [-1, 1] coordinates (recommended; learning rates and ``t_geod`` assume it).
        pool_size: irregular surface samples drawn once for the losses.
        seed: seed of the sample pool.
        name: a label (the config file's name).
    """

    coarsen: CoarsenSettings = field(default_factory=CoarsenSettings)
    start_level: int = 3
    stages: tuple[FitConfig, ...] = DEFAULT_STAGES
    stage_levels: tuple[int, ...] | None = None
    project: bool = True
    normalize: bool = True
    pool_size: int = 200_000
    seed: int = 0
    degenerate: str = "repair"
    unfitted_guard: bool = True
    stage_guard: bool = True
    name: str = "default"

    def __post_init__(self) -> None:
        if int(self.start_level) < 1:
            raise ValueError(f"RemeshConfig.start_level must be >= 1, got {self.start_level}")
        if not self.stages:
            raise ValueError("RemeshConfig.stages must list at least one fitting stage")
        if self.degenerate not in DEGENERATE_MODES:
            raise ValueError(f"RemeshConfig.degenerate must be one of {DEGENERATE_MODES}, got {self.degenerate!r}")
        if self.stage_levels is not None:
            levels = [int(level) for level in self.stage_levels]
            steps = np.diff([int(self.start_level)] + levels)
            if len(levels) != len(self.stages) or levels[0] != int(self.start_level) or not np.isin(steps, (0, 1)).all():
                raise ValueError(f"RemeshConfig.stage_levels: need one level per stage ({len(self.stages)}), starting at "
                                 f"start_level {self.start_level} and rising by 0 or 1, got {levels}")
            object.__setattr__(self, "stage_levels", tuple(levels))

    @property
    def levels(self) -> tuple[int, ...]:
        """The level each stage runs at."""
        if self.stage_levels is not None:
            return self.stage_levels
        return tuple(range(int(self.start_level), int(self.start_level) + len(self.stages)))

    @property
    def final_level(self) -> int:
        return self.levels[-1]

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> "RemeshConfig":
        """From a plain or OmegaConf mapping; ``stages`` is a list or a mapping of named stages
        (ordered by their ``level`` key if given, else by insertion). Unknown keys are errors."""
        values = _plain(values)
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"RemeshConfig: unknown settings {unknown}; known: {sorted(known)}")
        values = dict(values)
        if "coarsen" in values:
            coarsen = dict(values["coarsen"])
            extra = sorted(set(coarsen) - {f.name for f in fields(CoarsenSettings)})
            if extra:
                raise ValueError(f"RemeshConfig.coarsen: unknown settings {extra}")
            values["coarsen"] = CoarsenSettings(**coarsen)
        if "stages" in values:
            stages = values["stages"]
            if isinstance(stages, Mapping):
                items = [dict(stage) for stage in stages.values()]
                if all("level" in item for item in items):
                    items.sort(key=lambda item: item["level"])  # stable: stages of one level keep their order
                    levels = [int(item["level"]) for item in items]
                    start = int(values.get("start_level", levels[0]))
                    if levels != list(range(start, start + len(levels))):
                        values["stage_levels"] = tuple(levels)  # checked in __post_init__
                elif any("level" in item for item in items):
                    raise ValueError("RemeshConfig.stages: give every stage a level, or none")
                stages = items
            values["stages"] = tuple(
                FitConfig.from_mapping({k: v for k, v in dict(stage).items() if k != "level"}) for stage in stages
            )
        return cls(**values)

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "coarsen": dict(self.coarsen.__dict__),
            "start_level": int(self.start_level),
            "stages": [stage.to_dict() for stage in self.stages],
            **({"stage_levels": list(self.stage_levels)} if self.stage_levels is not None else {}),
            "project": bool(self.project),
            "normalize": bool(self.normalize),
            "pool_size": int(self.pool_size),
            "seed": int(self.seed),
            "degenerate": str(self.degenerate),
            "unfitted_guard": bool(self.unfitted_guard),
            "stage_guard": bool(self.stage_guard),
        }

    def identity(self) -> dict[str, Any]:
        """The settings that change the result (device, threads and name do not)."""
        resolved = self.to_dict()
        resolved.pop("name")
        for stage in resolved["stages"]:
            stage.pop("device")
            stage.pop("torch_threads")
        return resolved


@dataclass(frozen=True, eq=False)
class RemeshResult:
    """A semi-regular remeshing of one irregular mesh (DESIGN.md "A semi-regular mesh").

    Attributes:
        sr: the final (projected) SR mesh, in the irregular mesh's coordinates.
        parametrization: SR ↔ irregular barycentric maps (§6.2.4).
        fitted_vertices: SR positions after the last fit, before the projection.
        ir_vertices, ir_faces: the irregular mesh that was remeshed.
        histories: per stage, the loss history of the fit (``{stage: {term: (steps,)}}``).
        timings: seconds per pipeline stage.
        key: the cache key.
        parts: part labels of input and base mesh (None for results saved before they existed).
        warnings: what the user should know (topology changes, repaired faces, parts kept unfitted).
        diagnostics: JSON-ready details (per-part topology, post-check counts, guard sums).
    """

    sr: SemiRegularMesh
    parametrization: Parametrization
    fitted_vertices: np.ndarray
    ir_vertices: np.ndarray
    ir_faces: np.ndarray
    histories: dict[str, dict[str, np.ndarray]]
    timings: dict[str, float]
    config: dict[str, Any]
    key: str = ""
    parts: "PartLabels | None" = None
    warnings: tuple[str, ...] = ()
    diagnostics: dict[str, Any] = field(default_factory=dict)

    def transfer(self, ir_frames: np.ndarray) -> np.ndarray:
        """SR vertices ``(T, n_sr, 3)`` for irregular frames ``(T, n_ir, 3)`` of the same connectivity."""
        return transfer_to_frames(self.parametrization, ir_frames)


@dataclass(frozen=True, eq=False)
class SequenceRemeshing:
    """A remeshed sequence: the template's remeshing and the SR vertices of every frame."""

    result: RemeshResult
    frames: np.ndarray  # (T, n_sr, 3)
    template_frame: int


# --------------------------------------------------------------------------- code version / cache key

_CODE_FILES = ("coarsen.py", "_coarsen_kernels.py", "subdivide.py", "fit.py", "losses.py", "sinkhorn.py", "regularizers.py", "project.py", "parametrize.py", "pipeline.py")


def code_version() -> str:
    """Hash of the remeshing code (the modules of this package that shape the result)."""
    digest = hashlib.sha256(str(FORMAT_VERSION).encode())
    folder = Path(__file__).resolve().parent
    for name in _CODE_FILES:
        path = folder / name
        path = Unlogged(path)  # progress-only: the version ignores lines that only log
        digest.update(name.encode() + (path.read_bytes() if path.exists() else b"<missing>"))
    return digest.hexdigest()[:16]


def remeshing_key(vertices: np.ndarray, faces: np.ndarray, config: RemeshConfig) -> str:
    """Content key of a remeshing: mesh bytes + resolved config + code version."""
    return content_hash(
        np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int64),
        params={"config": config.identity(), "code": code_version()},
    )


# --------------------------------------------------------------------------- the pipeline


def _coarsen(
    vertices: np.ndarray, faces: np.ndarray, settings: CoarsenSettings, source: str | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, dict]:
    """Coarse base mesh (§6.1) with unreferenced vertices removed, the base vertex every input
    vertex was merged into (-1: none) and the coarsener's clean-up counts.

    Raises:
        MeshDataError: the coarsener refused the target (naming ``source``).
    """
    from meshae.remesh.coarsen import coarsen

    try:
        result = coarsen(
            vertices, faces, settings.target_faces,
            edge_weight=settings.edge_weight, area_weight=settings.area_weight,
            manifold_guard_faces=settings.manifold_guard_faces, preserve_boundary=settings.preserve_boundary,
        )
    except MeshDataError:
        raise
    except ValueError as error:
        raise MeshDataError(f"coarsening to {settings.target_faces} base faces refused: {error}", source) from error
    base_vertices, base_faces = np.asarray(result.vertices, dtype=np.float64), np.asarray(result.faces, dtype=np.int64)
    used = np.unique(base_faces)
    remap = np.full(len(base_vertices), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    vertex_map = getattr(result, "vertex_map", None)
    if vertex_map is not None:
        vertex_map = np.asarray(vertex_map, dtype=np.int64)
        vertex_map = np.where(vertex_map >= 0, remap[np.maximum(vertex_map, 0)], -1)
    info = {k: (int(v) if isinstance(v, (int, np.integer)) else v) for k, v in dict(getattr(result, "info", {}) or {}).items()
            if isinstance(v, (int, float, str, bool, np.integer, np.floating))}
    return base_vertices[used], remap[base_faces], vertex_map, info


def _check_input(vertices: np.ndarray, faces: np.ndarray, config: RemeshConfig, source: str | None) -> Mesh:
    mesh = Mesh(vertices, faces, name=source or "", source=source)  # shapes, NaN, index range
    target = int(config.coarsen.target_faces)
    n_components, _, _ = connected_components(mesh.faces, mesh.n_vertices)
    # A closed component needs at least a tetrahedron's 4 faces, an open one at least 1 face.
    if target < n_components:
        raise MeshDataError(
            f"target face count {target} is below the number of connected components ({n_components}): "
            "every component keeps at least one face", source,
        )
    if target < 4 and n_components == 1 and _is_closed(mesh.faces):
        raise MeshDataError(f"target face count {target} is below 4, the fewest faces of a closed surface", source)
    if target > mesh.n_faces:
        raise MeshDataError(f"target face count {target} exceeds the mesh's {mesh.n_faces} faces", source)
    return mesh


def _is_closed(faces: np.ndarray) -> bool:
    from meshae.geometry.topology import boundary_edges

    return len(boundary_edges(faces)) == 0


# --------------------------------------------------------------------------- parts, post-check, guard


@dataclass(frozen=True, eq=False)
class PartLabels:
    """The part of every input vertex and face and of every base face (§7.2 iii on multi-part meshes).

    A part is a connected component of the input together with the base component it was
    coarsened into (from the coarsener's vertex map). The coarsener merges coincident vertices,
    so input components that touch at identical positions become one base component and share
    one part. Label -1: an unreferenced input vertex, or an input component without base faces.
    """

    ir_vertex: np.ndarray  # (n_ir,)
    ir_face: np.ndarray  # (m_ir,)
    base_face: np.ndarray  # (nb,)

    @property
    def n_parts(self) -> int:
        return int(max(self.ir_face.max(initial=-1), self.base_face.max(initial=-1)) + 1)

    def sr_vertex(self, sr: SemiRegularMesh) -> np.ndarray:
        """Part of every SR vertex (the part of its patch's base face)."""
        labels = np.full(sr.n_vertices, -1, dtype=np.int64)
        labels[sr.patch_vertices] = self.base_face[:, None]
        return labels

    def sr_face(self, sr: SemiRegularMesh) -> np.ndarray:
        return self.base_face[sr.face_base]


def _part_labels(
    ir_vertices: np.ndarray, ir_faces: np.ndarray, base_vertices: np.ndarray, base_faces: np.ndarray,
    vertex_map: np.ndarray | None,
) -> PartLabels:
    """Join input and base components into parts through the coarsener's vertex map (or, without
    one, through the nearest input vertex of every base vertex)."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components as graph_components

    n_ir, n_base = len(ir_vertices), len(base_vertices)
    k_ir, ir_vlab, ir_flab = connected_components(ir_faces, n_ir)
    k_base, base_vlab, base_flab = connected_components(base_faces, n_base)
    if vertex_map is not None and len(vertex_map) == n_ir:
        ok = (vertex_map >= 0) & (ir_vlab >= 0)
        ir_side, base_side = ir_vlab[ok], base_vlab[vertex_map[ok]]
        keep = base_side >= 0
        ir_side, base_side = ir_side[keep], base_side[keep]
    else:
        ir_side, base_side = np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    unpaired = np.setdiff1d(np.arange(k_base), base_side)
    if len(unpaired):  # no vertex map (or a base component it misses): the nearest input vertex
        from scipy.spatial import cKDTree

        used = np.flatnonzero(ir_vlab >= 0)
        rows = np.flatnonzero(np.isin(base_vlab, unpaired))
        _, nearest = cKDTree(ir_vertices[used]).query(base_vertices[rows])
        ir_side = np.concatenate([ir_side, ir_vlab[used[nearest]]])
        base_side = np.concatenate([base_side, base_vlab[rows]])
    graph = sp.coo_matrix((np.ones(len(ir_side)), (ir_side, k_ir + base_side)), shape=(k_ir + k_base,) * 2)
    _, node = graph_components(graph, directed=False)
    # parts numbered by first appearance among the base faces; input components without base faces: -1
    order = node[k_ir + base_flab]
    _, first = np.unique(order, return_index=True)
    rank = np.full(node.max() + 1, -1, dtype=np.int64)
    rank[order[np.sort(first)]] = np.arange(len(first))
    ir_node = np.where(ir_vlab >= 0, node[np.maximum(ir_vlab, 0)], -1)
    ir_vertex = np.where(ir_node >= 0, rank[np.maximum(ir_node, 0)], -1)
    return PartLabels(ir_vertex=ir_vertex, ir_face=rank[node[ir_flab]], base_face=rank[order])


@dataclass(frozen=True)
class SurfaceCheck:
    """Post-check of an SR surface: zero-area faces and faces whose unit normal is NaN."""

    n_faces: int
    zero_area: np.ndarray  # face ids with area <= rtol * mean face area
    nan_normals: np.ndarray  # face ids whose normal cannot be normalized (zero or non-finite cross product)

    @property
    def ok(self) -> bool:
        return len(self.zero_area) == 0 and len(self.nan_normals) == 0

    @property
    def bad_faces(self) -> np.ndarray:
        return np.union1d(self.zero_area, self.nan_normals)

    def describe(self) -> str:
        return (f"{len(self.zero_area)} zero-area faces and {len(self.nan_normals)} faces with NaN normals "
                f"(of {self.n_faces})")


def check_surface(vertices: np.ndarray, faces: np.ndarray, rtol: float = ZERO_AREA_RTOL) -> SurfaceCheck:
    """Count zero-area faces (area at most ``rtol`` times the mean face area) and NaN normals.

    :func:`~meshae.remesh.subdivide.check_semiregular` checks the structure only; this is the
    geometric check of the final SR mesh (collapsed vertices after a projection).
    """
    corners = np.asarray(vertices, dtype=np.float64)[np.asarray(faces, dtype=np.int64)]
    cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    norm = np.linalg.norm(cross, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        normals = cross / norm[:, None]
    area = 0.5 * norm
    finite = np.isfinite(area)
    mean = float(area[finite].mean()) if finite.any() else 0.0
    zero = ~finite | (area <= rtol * mean)
    return SurfaceCheck(n_faces=len(faces), zero_area=np.flatnonzero(zero),
                        nan_normals=np.flatnonzero(~np.isfinite(normals).all(axis=1)))


def _smoothing_operator(faces: np.ndarray, n_vertices: int):
    """Uniform averaging over the 1-ring; boundary vertices over their boundary neighbours only
    (so that a repair does not pull an open boundary inwards)."""
    import scipy.sparse as sp

    ring = adjacency_matrix(faces, n_vertices).tocsr().astype(np.float64)
    ring.data[:] = 1.0
    border = boundary_edges(faces)
    if len(border):
        on_border = np.zeros(n_vertices, dtype=bool)
        on_border[border.ravel()] = True
        rows = np.concatenate([border[:, 0], border[:, 1]])
        cols = np.concatenate([border[:, 1], border[:, 0]])
        along = sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n_vertices, n_vertices))
        along.data[:] = 1.0
        keep = sp.diags((~on_border).astype(np.float64))
        ring = (keep @ ring + sp.diags(on_border.astype(np.float64)) @ along).tocsr()
    degree = np.asarray(ring.sum(axis=1)).reshape(-1)
    return sp.diags(1.0 / np.maximum(degree, 1.0)) @ ring, ring


def _repair(vertices: np.ndarray, faces: np.ndarray, project, max_rounds: int = 60) -> tuple[np.ndarray, int, int, SurfaceCheck]:
    """Move the vertices of degenerate faces to the average of their neighbours and back onto the
    surface (``project(points, vertex_ids)``, or nothing), widening the moved region by one ring
    whenever a round does not reduce the count. Returns positions, vertices moved, rounds, check."""
    vertices = np.array(vertices, dtype=np.float64)
    average, ring = _smoothing_operator(faces, len(vertices))
    moved = np.zeros(len(vertices), dtype=bool)
    widen, best, rounds = 0, np.inf, 0
    check = check_surface(vertices, faces)
    while not check.ok and rounds < max_rounds:
        rounds += 1
        active = np.zeros(len(vertices), dtype=bool)
        active[faces[check.bad_faces].ravel()] = True
        for _ in range(widen):
            active |= (ring @ active.astype(np.float64)) > 0
        ids = np.flatnonzero(active)
        target = (average @ vertices)[ids]
        vertices[ids] = target if project is None else project(target, ids)
        moved[ids] = True
        count = len(check.bad_faces)
        check = check_surface(vertices, faces)
        if len(check.bad_faces) >= min(count, best):
            widen += 1
        best = min(best, count)
    return vertices, int(moved.sum()), rounds, check


def _settle(
    vertices: np.ndarray, sr: SemiRegularMesh, ir_vertices: np.ndarray, ir_faces: np.ndarray,
    parts: PartLabels | None, project: bool, degenerate: str, source: str | None, label: str,
) -> tuple[np.ndarray, dict[str, Any], list[str]]:
    """Project SR positions onto the input within their parts (§7.2 iii) and post-check them:
    zero-area faces or NaN normals are repaired (or refused with ``degenerate="fail"``)."""
    point_parts = None if parts is None else parts.sr_vertex(sr)

    def onto_surface(points: np.ndarray, ids: np.ndarray | None = None) -> np.ndarray:
        labels = None if point_parts is None else (point_parts if ids is None else point_parts[ids])
        return project_to_surface(points, ir_vertices, ir_faces, source, point_parts=labels,
                                  face_parts=None if parts is None else parts.ir_face).points

    settled = onto_surface(vertices) if project else np.array(vertices, dtype=np.float64)
    check = check_surface(settled, sr.faces)
    report: dict[str, Any] = {"zero_area_faces": int(len(check.zero_area)), "nan_normal_faces": int(len(check.nan_normals)),
                              "repaired_vertices": 0, "repair_rounds": 0}
    if check.ok:
        return settled, report, []
    what = f"{label} SR mesh: {check.describe()} after the {'projection' if project else 'fit'}"
    if degenerate == "fail":
        raise MeshDataError(f"{what} (config degenerate: fail)", source)
    settled, moved, rounds, after = _repair(settled, sr.faces, onto_surface if project else None)
    report.update(repaired_vertices=moved, repair_rounds=rounds)
    if not after.ok:
        raise MeshDataError(f"{what}; the repair ({moved} vertices moved, {rounds} rounds) left {after.describe()}", source)
    message = (f"{what}; repaired: {moved} SR vertices moved to the average of their neighbours and "
               f"re-projected onto their part ({rounds} rounds)")
    _log.warning("%s", message)
    return settled, report, [message]


def _ir_sq_distances(
    sr_vertices: np.ndarray, sr: SemiRegularMesh, ir_vertices: np.ndarray, parts: PartLabels | None
) -> np.ndarray:
    """Squared distance of every input vertex to the SR surface of its part."""
    projection = project_to_surface(
        ir_vertices, sr_vertices, sr.faces, "semi-regular mesh",
        point_parts=None if parts is None else parts.ir_vertex, face_parts=None if parts is None else parts.sr_face(sr),
    )
    return projection.distance**2


def _part_sq_sums(settled: np.ndarray, sr: SemiRegularMesh, ir_vertices: np.ndarray, parts: PartLabels) -> np.ndarray:
    """Per part, the sum of squared distances of the input vertices to the SR surface with the
    (projected) SR positions ``settled``: the template's RecErr, split by part."""
    return np.bincount(parts.ir_vertex + 1, _ir_sq_distances(settled, sr, ir_vertices, parts), parts.n_parts + 1)[1:]


def _guard_stage(
    start: SemiRegularMesh, fitted: SemiRegularMesh, ir_vertices: np.ndarray, ir_faces: np.ndarray,
    parts: PartLabels, source: str | None,
) -> tuple[SemiRegularMesh, dict[str, Any]]:
    """``fitted``, with the parts where it ends farther from the input than ``start`` reset to ``start``."""
    def projected(mesh: SemiRegularMesh) -> np.ndarray:
        return project_to_surface(mesh.vertices, ir_vertices, ir_faces, source, point_parts=parts.sr_vertex(mesh),
                                  face_parts=parts.ir_face).points

    before = _part_sq_sums(projected(start), start, ir_vertices, parts)
    after = _part_sq_sums(projected(fitted), fitted, ir_vertices, parts)
    undone = np.flatnonzero(after > before)
    if len(undone):
        log.info("remesh %s: stage undone on %d of %d parts (template error %.4g -> %.4g there)", source or "", len(undone),
                 parts.n_parts, before[undone].sum(), after[undone].sum())  # progress-only
        keep = np.isin(parts.sr_vertex(fitted), undone)
        fitted = fitted.with_vertices(np.where(keep[:, None], start.vertices, fitted.vertices))
    return fitted, {"sum_sq_start": before.tolist(), "sum_sq_fitted": after.tolist(), "parts_undone": undone.tolist()}


def _parametrize_parts(
    sr_vertices: np.ndarray, sr: SemiRegularMesh, ir_vertices: np.ndarray, ir_faces: np.ndarray, parts: PartLabels | None
) -> Parametrization:
    """§6.2.4 both ways, every projection within its part (:func:`parametrize` without parts)."""
    if parts is None:
        return parametrize(sr_vertices, sr.faces, ir_vertices, ir_faces)
    to_ir = project_to_surface(sr_vertices, ir_vertices, ir_faces, "irregular template",
                               point_parts=parts.sr_vertex(sr), face_parts=parts.ir_face)
    to_sr = project_to_surface(ir_vertices, sr_vertices, sr.faces, "semi-regular mesh",
                               point_parts=parts.ir_vertex, face_parts=parts.sr_face(sr))
    return Parametrization(
        sr_on_ir=BarycentricMap.from_projection(to_ir, ir_faces, len(ir_vertices)),
        ir_on_sr=BarycentricMap.from_projection(to_sr, sr.faces, len(sr_vertices)),
        sr_distance=to_ir.distance, ir_distance=to_sr.distance,
    )


def part_topology(faces: np.ndarray, n_vertices: int | None = None) -> list[dict[str, int]]:
    """Per connected component (in order of first face): vertices, faces, boundary loops, Euler characteristic."""
    faces = np.asarray(faces, dtype=np.int64)
    _, _, face_labels = connected_components(faces, n_vertices)
    order = np.argsort(face_labels, kind="stable")
    splits = np.flatnonzero(np.diff(face_labels[order])) + 1
    rows = []
    for component, members in enumerate(np.split(order, splits)):
        part = faces[members]
        rows.append({"component": component, "vertices": int(np.unique(part).size), "faces": int(len(part)),
                     "boundary_loops": len(boundary_loops(part)), "euler": int(euler_characteristic(part))})
    return rows


def _describe_parts(rows: list[dict]) -> str:
    loops, euler = sum(r["boundary_loops"] for r in rows), sum(r["euler"] for r in rows)
    return (f"{len(rows)} component{'s' if len(rows) != 1 else ''}, {sum(r['faces'] for r in rows)} faces, "
            f"{loops} boundary loop{'s' if loops != 1 else ''}, χ = {euler}")


def _topology_report(
    ir_faces: np.ndarray, n_ir: int, base_faces: np.ndarray, parts: PartLabels, settings: CoarsenSettings
) -> tuple[dict[str, Any], list[str]]:
    """Per-part topology of input and base mesh, and a warning per part whose topology changed."""
    _, _, ir_flab = connected_components(ir_faces, n_ir)
    _, _, base_flab = connected_components(base_faces)
    first_ir = np.unique(ir_flab, return_index=True)[1]
    first_base = np.unique(base_flab, return_index=True)[1]
    ir_rows = part_topology(ir_faces, n_ir)
    base_rows = part_topology(base_faces)
    for row, face in zip(ir_rows, first_ir):
        row["part"] = int(parts.ir_face[face])
    for row, face in zip(base_rows, first_base):
        row["part"] = int(parts.base_face[face])
    k_nm = settings.manifold_guard_faces
    guard = f"k_nm = {k_nm}" if k_nm is not None else f"k_nm = 10 k* = {10 * int(settings.target_faces)}"
    warnings = []
    for part in sorted({r["part"] for r in ir_rows} | {r["part"] for r in base_rows}):
        inputs = [r for r in ir_rows if r["part"] == part]
        bases = [r for r in base_rows if r["part"] == part]
        if part < 0:
            warnings.append(f"input components {[r['component'] for r in inputs]} have no base faces: "
                            "they are not remeshed")
            continue
        same = (len(inputs) == len(bases) and sum(r["euler"] for r in inputs) == sum(r["euler"] for r in bases)
                and sum(r["boundary_loops"] for r in inputs) == sum(r["boundary_loops"] for r in bases))
        if not same:
            warnings.append(
                f"part {part}: the input has {_describe_parts(inputs)} but the base mesh {_describe_parts(bases)}: "
                f"coarsening changed its topology, and the SR mesh has the base mesh's (the manifold guard acts only "
                f"below {guard} faces, §6.1; raise coarsen.target_faces or coarsen.manifold_guard_faces to keep it)"
            )
    for message in warnings:
        _log.warning("%s", message)
    return {"input": ir_rows, "base": base_rows, "manifold_guard_faces": k_nm}, warnings


def unfitted_remeshing(result: "RemeshResult", *, degenerate: str = "repair", project: bool = True,
                       source: str | None = None) -> "RemeshResult":
    """The remeshing *without fitting*: the base mesh of ``result`` subdivided to the same level
    (midpoints), projected within its parts, post-checked and parametrized. The reference a fit
    must beat (issue 11: the ``default`` config must never do worse than this)."""
    began = time.perf_counter()
    sr = subdivide(result.sr.base_vertices, result.sr.base_faces, result.sr.level)
    vertices, report, warnings = _settle(sr.vertices, sr, result.ir_vertices, result.ir_faces, result.parts,
                                         project, degenerate, source, "unfitted")
    sr = sr.with_vertices(vertices)
    parametrization = _parametrize_parts(sr.vertices, sr, result.ir_vertices, result.ir_faces, result.parts)
    return RemeshResult(
        sr=sr, parametrization=parametrization, fitted_vertices=subdivide(result.sr.base_vertices, result.sr.base_faces,
                                                                          result.sr.level).vertices,
        ir_vertices=result.ir_vertices, ir_faces=result.ir_faces, histories={},
        timings={"unfitted": time.perf_counter() - began}, config={**result.config, "stages": []}, key="",
        parts=result.parts, warnings=tuple(warnings), diagnostics={"post_check": report},
    )


def remesh_mesh(
    vertices: np.ndarray,
    faces: np.ndarray,
    config: RemeshConfig | Mapping[str, Any] | None = None,
    *,
    source: str | None = None,
    use_cache: bool = True,
    cache_directory: str | Path | None = None,
) -> RemeshResult:
    """Remesh one irregular mesh to a semi-regular one (§7.2 (i)–(iii)); cached by content.

    Raises:
        MeshDataError: malformed input (NaN, bad indices, no faces), a target face count the
            topology does not allow (below the component count, above the face count) or one the
            coarsening cannot reach (with its reason), a fitting stage the mesh does not admit
            (the boundary loss on a closed mesh), or degenerate SR faces after the projection
            that were not repaired; every one names ``source``.
    """
    config = config if isinstance(config, RemeshConfig) else RemeshConfig.from_mapping(config or {})
    mesh = _check_input(vertices, faces, config, source)
    key = remeshing_key(mesh.vertices, mesh.faces, config)
    cache = NpzCache(Path(cache_directory) if cache_directory else cache_dir() / "remesh", "remesh")
    if use_cache:
        cached = cache.load(key)
        if cached is not None:
            return _from_arrays(cached)
    result = _run(mesh, config, key, source)
    if use_cache:
        cache.store(key, _to_arrays(result))
    return result


def _run(mesh: Mesh, config: RemeshConfig, key: str, source: str | None) -> RemeshResult:
    timings: dict[str, float] = {}
    if config.normalize:
        ir_vertices, params = normalize_to_unit_cube(mesh.vertices, keep_aspect=True, method="centered")
    else:
        ir_vertices, params = mesh.vertices, NormalizationParams(center=np.zeros(3), scale=np.asarray(1.0))
    ir_faces = mesh.faces
    log.info("remesh %s: %d vertices, %d faces; coarsening to %d base faces", source or key[:12], len(ir_vertices), len(ir_faces), config.coarsen.target_faces)  # progress-only

    began = time.perf_counter()
    base_vertices, base_faces, vertex_map, coarsen_info = _coarsen(ir_vertices, ir_faces, config.coarsen, source)
    timings["coarsen"] = time.perf_counter() - began
    parts = _part_labels(ir_vertices, ir_faces, base_vertices, base_faces, vertex_map)
    diagnostics: dict[str, Any] = {"coarsen": coarsen_info}
    diagnostics["topology"], warnings = _topology_report(ir_faces, len(ir_vertices), base_faces, parts, config.coarsen)
    log.info("remesh %s: coarsened to %d faces in %.1f s", source or key[:12], len(base_faces), timings["coarsen"])  # progress-only

    began = time.perf_counter()
    sr = subdivide(base_vertices, base_faces, config.start_level)
    timings["subdivide"] = time.perf_counter() - began
    target = FitTarget(ir_vertices, ir_faces, pool_size=config.pool_size, seed=config.seed)
    histories: dict[str, dict[str, np.ndarray]] = {}
    for index, (stage, level) in enumerate(zip(config.stages, config.levels)):
        while sr.level < level:
            sr = sr.refine()
        log.info("remesh %s: stage %d/%d, level %d, loss %s, at most %d steps", source or key[:12], index + 1, len(config.stages), sr.level, stage.loss, stage.iterations)  # progress-only
        name = f"fit_level{sr.level}_{stage.loss}"
        if name in histories:  # a second stage of the same loss on one level
            name = f"{name}_{index + 1}"
        start = sr
        try:
            sr, record = fit_semiregular(sr, target, stage)
        except ValueError as error:
            raise MeshDataError(f"fitting stage {name}: {error}", source) from error
        histories[name] = record.history
        timings[name] = record.seconds
        if config.stage_guard and index > 0:
            began = time.perf_counter()
            sr, diagnostics.setdefault("stage_guard", {})[name] = _guard_stage(start, sr, ir_vertices, ir_faces, parts, source)
            timings[f"{name}_guard"] = time.perf_counter() - began
    fitted_vertices = sr.vertices.copy()

    began = time.perf_counter()
    settled, diagnostics["post_check"], messages = _settle(
        sr.vertices, sr, ir_vertices, ir_faces, parts, config.project, config.degenerate, source, "fitted")
    warnings += messages
    timings["project"] = time.perf_counter() - began
    if config.unfitted_guard:
        began = time.perf_counter()
        plain = subdivide(base_vertices, base_faces, sr.level)
        assert np.array_equal(plain.faces, sr.faces), "refinement and subdivision disagree on the SR connectivity"
        plain_settled, diagnostics["post_check_unfitted"], plain_messages = _settle(
            plain.vertices, plain, ir_vertices, ir_faces, parts, config.project, config.degenerate, source, "unfitted")
        fit_sq = _part_sq_sums(settled, sr, ir_vertices, parts)
        plain_sq = _part_sq_sums(plain_settled, sr, ir_vertices, parts)
        worse = np.flatnonzero(plain_sq < fit_sq)
        diagnostics["guard"] = {"sum_sq_fitted": fit_sq.tolist(), "sum_sq_unfitted": plain_sq.tolist(),
                                "parts_unfitted": worse.tolist()}
        if len(worse):
            take = np.isin(parts.sr_vertex(sr), worse)
            settled = np.where(take[:, None], plain_settled, settled)
            fitted_vertices = np.where(take[:, None], plain.vertices, fitted_vertices)
            warnings += [m for m in plain_messages]
            message = (f"the fit left {len(worse)} of {parts.n_parts} parts farther from the input than the plain "
                       f"subdivision of their base mesh (sums of squared input-vertex distances in the fitting coordinates: "
                       + ", ".join(f"part {p} {fit_sq[p]:.3g} fitted vs {plain_sq[p]:.3g} unfitted" for p in worse[:10])
                       + (", ..." if len(worse) > 10 else "")
                       + "); kept the unfitted SR mesh there (unfitted_guard)")
            _log.warning("%s", message)
            warnings.append(message)
        timings["unfitted_guard"] = time.perf_counter() - began
    sr = sr.with_vertices(settled)
    final = check_surface(sr.vertices, sr.faces)
    if not final.ok:
        raise MeshDataError(f"remeshing produced degenerate SR faces: {final.describe()}", source)
    problems = check_semiregular(sr)
    if problems:
        raise MeshDataError(f"remeshing produced an invalid semi-regular mesh: {'; '.join(problems)}", source)

    # back to the input coordinates; barycentric coordinates do not change under the similarity
    sr = _map_sr(sr, params.invert)
    fitted_vertices = params.invert(fitted_vertices)
    began = time.perf_counter()
    parametrization = _parametrize_parts(sr.vertices, sr, mesh.vertices, mesh.faces, parts)
    timings["parametrize"] = time.perf_counter() - began
    log.info("remesh %s: done (%s)", source or key[:12], ", ".join(f"{step} {seconds:.1f} s" for step, seconds in timings.items()))  # progress-only
    return RemeshResult(
        sr=sr, parametrization=parametrization, fitted_vertices=fitted_vertices,
        ir_vertices=mesh.vertices, ir_faces=mesh.faces, histories=histories, timings=timings,
        config=config.to_dict(), key=key, parts=parts, warnings=tuple(warnings), diagnostics=diagnostics,
    )


def _map_sr(sr: SemiRegularMesh, transform) -> SemiRegularMesh:
    from dataclasses import replace

    return replace(sr, vertices=transform(sr.vertices), base_vertices=transform(sr.base_vertices))


def remesh_sequence(
    sequence,
    config: RemeshConfig | Mapping[str, Any] | None = None,
    *,
    template_frame: int = 0,
    template_vertices: np.ndarray | None = None,
    use_cache: bool = True,
) -> SequenceRemeshing:
    """Remesh a sequence of one connectivity: its template (``template_frame``, or explicit
    ``template_vertices`` such as a reference pose) is remeshed and the SR mesh transferred to
    every frame through the barycentric parametrization (§6.2.4)."""
    frames = np.asarray(sequence.vertices, dtype=np.float64)
    if template_vertices is None:
        if not -len(frames) <= template_frame < len(frames):
            raise IndexError(f"template_frame {template_frame} out of range for {len(frames)} frames")
        template_vertices = frames[template_frame]
    result = remesh_mesh(template_vertices, sequence.faces, config, source=sequence.name, use_cache=use_cache)
    return SequenceRemeshing(result=result, frames=result.transfer(frames), template_frame=int(template_frame))


# --------------------------------------------------------------------------- save / load


def _to_arrays(result: RemeshResult) -> dict[str, np.ndarray]:
    arrays = {f"sr_{name}": np.asarray(getattr(result.sr, name)) for name in _SR_FIELDS}
    param = result.parametrization
    arrays.update(
        format_version=np.array(FORMAT_VERSION),
        sr_level=np.array(result.sr.level),
        sr_on_ir_face=param.sr_on_ir.face_index, sr_on_ir_barycentric=param.sr_on_ir.barycentric,
        ir_on_sr_face=param.ir_on_sr.face_index, ir_on_sr_barycentric=param.ir_on_sr.barycentric,
        sr_distance=param.sr_distance, ir_distance=param.ir_distance,
        fitted_vertices=result.fitted_vertices, ir_vertices=result.ir_vertices, ir_faces=result.ir_faces,
        timings=np.array(json.dumps(result.timings)), config=np.array(json.dumps(result.config)),
        key=np.array(result.key), stages=np.array(json.dumps(sorted(result.histories))),
        warnings=np.array(json.dumps(list(result.warnings))), diagnostics=np.array(json.dumps(result.diagnostics)),
    )
    if result.parts is not None:
        arrays.update(part_ir_vertex=result.parts.ir_vertex, part_ir_face=result.parts.ir_face,
                      part_base_face=result.parts.base_face)
    for stage, history in result.histories.items():
        for term, values in history.items():
            arrays[f"history__{stage}__{term}"] = np.asarray(values)
    return arrays


def _from_arrays(arrays: Mapping[str, np.ndarray]) -> RemeshResult:
    if int(arrays["format_version"]) != FORMAT_VERSION:
        raise MeshDataError(f"remeshing file format {int(arrays['format_version'])}, expected {FORMAT_VERSION}")
    sr = SemiRegularMesh(level=int(arrays["sr_level"]), **{name: np.asarray(arrays[f"sr_{name}"]) for name in _SR_FIELDS})
    ir_faces = np.asarray(arrays["ir_faces"])
    n_ir = len(arrays["ir_vertices"])
    parametrization = Parametrization(
        sr_on_ir=BarycentricMap(np.asarray(arrays["sr_on_ir_face"]), np.asarray(arrays["sr_on_ir_barycentric"]), ir_faces, n_ir),
        ir_on_sr=BarycentricMap(np.asarray(arrays["ir_on_sr_face"]), np.asarray(arrays["ir_on_sr_barycentric"]), sr.faces, sr.n_vertices),
        sr_distance=np.asarray(arrays["sr_distance"]), ir_distance=np.asarray(arrays["ir_distance"]),
    )
    histories: dict[str, dict[str, np.ndarray]] = {stage: {} for stage in json.loads(str(arrays["stages"]))}
    for name, values in arrays.items():
        if name.startswith("history__"):
            _, stage, term = name.split("__", 2)
            histories.setdefault(stage, {})[term] = np.asarray(values)
    parts = None
    if all(f"part_{name}" in arrays for name in ("ir_vertex", "ir_face", "base_face")):
        parts = PartLabels(*(np.asarray(arrays[f"part_{name}"], dtype=np.int64) for name in ("ir_vertex", "ir_face", "base_face")))
    return RemeshResult(
        sr=sr, parametrization=parametrization, fitted_vertices=np.asarray(arrays["fitted_vertices"]),
        ir_vertices=np.asarray(arrays["ir_vertices"]), ir_faces=ir_faces, histories=histories,
        timings=json.loads(str(arrays["timings"])), config=json.loads(str(arrays["config"])), key=str(arrays["key"]),
        parts=parts, warnings=tuple(json.loads(str(arrays["warnings"]))) if "warnings" in arrays else (),
        diagnostics=json.loads(str(arrays["diagnostics"])) if "diagnostics" in arrays else {},
    )


def save_remeshing(result: RemeshResult, path: str | Path) -> Path:
    """Write a remeshing result as one npz (no pickles), atomically."""
    path = Path(path)
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as handle:
            np.savez_compressed(handle, **_to_arrays(result))
    return path


def load_remeshing(path: str | Path) -> RemeshResult:
    """Read a file written by :func:`save_remeshing`."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files}
    except (OSError, ValueError) as error:
        raise MeshDataError(f"cannot read remeshing result: {error}", path) from error
    missing = [name for name in ("format_version", "sr_vertices", "ir_on_sr_face") if name not in arrays]
    if missing:
        raise MeshDataError(f"not a remeshing result (missing {missing})", path)
    return _from_arrays(arrays)


def _plain(values: Any) -> Any:
    """OmegaConf containers to plain Python (without importing OmegaConf if not needed)."""
    if hasattr(values, "_metadata") and hasattr(values, "_get_node"):
        from omegaconf import OmegaConf

        return OmegaConf.to_container(values, resolve=True)
    return dict(values)
