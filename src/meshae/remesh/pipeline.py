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

Results are cached on disk under a content key (irregular mesh bytes + resolved config + code
version) as an npz (:func:`save_remeshing` / :func:`load_remeshing`, atomic writes).
:func:`remesh_sequence` remeshes the template frame of a :class:`MeshSequence` and transfers the
SR mesh to every frame through the parametrization.
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from meshae.errors import MeshDataError
from meshae.geometry.mesh import Mesh
from meshae.geometry.normalize import NormalizationParams, normalize_to_unit_cube
from meshae.geometry.topology import connected_components
from meshae.paths import cache_dir
from meshae.remesh.fit import FitConfig, FitTarget, fit_semiregular
from meshae.remesh.parametrize import BarycentricMap, Parametrization, parametrize, transfer_to_frames
from meshae.remesh.project import project_to_surface
from meshae.remesh.subdivide import SemiRegularMesh, check_semiregular, subdivide
from meshae.utils.atomic import atomic_path
from meshae.utils.cache import NpzCache, content_hash

__all__ = [
    "CoarsenSettings",
    "RemeshConfig",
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
_SR_FIELDS = ("base_vertices", "base_faces", "vertices", "faces", "face_base", "patch_vertices", "vertex_level")


@dataclass(frozen=True)
class CoarsenSettings:
    """Arguments of :func:`meshae.remesh.coarsen.coarsen` (§6.1): ``k*``, ``λ_E``, ``λ_F``, ``k_nm``."""

    target_faces: int = 115
    edge_weight: float = 0.0
    area_weight: float = 0.0
    manifold_guard_faces: int | None = None  # k_nm; None: the coarsener's default (10 k*)
    preserve_boundary: bool = True


@dataclass(frozen=True)
class RemeshConfig:
    """A resolved remeshing configuration (what ``conf/remesh/*.yaml`` holds).

    Attributes:
        coarsen: coarsening settings.
        start_level: level of the first subdivision (3 in the thesis).
        stages: fitting stages in order; ``stages[k]`` runs at level ``start_level + k``
            (thesis: chamfer at 3, OT at 4).
        project: project the final SR vertices onto the irregular surface (§7.2 iii).
        normalize: fit in [-1, 1] coordinates (recommended; learning rates and ``t_geod`` assume it).
        pool_size: irregular surface samples drawn once for the losses.
        seed: seed of the sample pool.
        name: a label (the config file's name).
    """

    coarsen: CoarsenSettings = field(default_factory=CoarsenSettings)
    start_level: int = 3
    stages: tuple[FitConfig, ...] = (
        FitConfig(loss="chamfer", w_edge=1.0, w_laplacian=0.1, w_normal=0.001),
        FitConfig(loss="ot", w_edge=1e-4, w_laplacian=0.01, w_normal=0.001),
    )
    project: bool = True
    normalize: bool = True
    pool_size: int = 200_000
    seed: int = 0
    name: str = "default"

    def __post_init__(self) -> None:
        if int(self.start_level) < 1:
            raise ValueError(f"RemeshConfig.start_level must be >= 1, got {self.start_level}")
        if not self.stages:
            raise ValueError("RemeshConfig.stages must list at least one fitting stage")

    @property
    def final_level(self) -> int:
        return int(self.start_level) + len(self.stages) - 1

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
                    items.sort(key=lambda item: item["level"])
                    levels = [item["level"] for item in items]
                    start = int(values.get("start_level", levels[0]))
                    if levels != list(range(start, start + len(levels))):
                        raise ValueError(f"RemeshConfig.stages: levels must be consecutive from start_level {start}, got {levels}")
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
            "project": bool(self.project),
            "normalize": bool(self.normalize),
            "pool_size": int(self.pool_size),
            "seed": int(self.seed),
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

_CODE_FILES = ("coarsen.py", "subdivide.py", "fit.py", "losses.py", "regularizers.py", "project.py", "parametrize.py", "pipeline.py")


def code_version() -> str:
    """Hash of the remeshing code (the modules of this package that shape the result)."""
    digest = hashlib.sha256(str(FORMAT_VERSION).encode())
    folder = Path(__file__).resolve().parent
    for name in _CODE_FILES:
        path = folder / name
        digest.update(name.encode() + (path.read_bytes() if path.exists() else b"<missing>"))
    return digest.hexdigest()[:16]


def remeshing_key(vertices: np.ndarray, faces: np.ndarray, config: RemeshConfig) -> str:
    """Content key of a remeshing: mesh bytes + resolved config + code version."""
    return content_hash(
        np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int64),
        params={"config": config.identity(), "code": code_version()},
    )


# --------------------------------------------------------------------------- the pipeline


def _coarsen(vertices: np.ndarray, faces: np.ndarray, settings: CoarsenSettings) -> tuple[np.ndarray, np.ndarray]:
    """Coarse base mesh (§6.1) with unreferenced vertices removed."""
    from meshae.remesh.coarsen import coarsen

    result = coarsen(
        vertices, faces, settings.target_faces,
        edge_weight=settings.edge_weight, area_weight=settings.area_weight,
        manifold_guard_faces=settings.manifold_guard_faces, preserve_boundary=settings.preserve_boundary,
    )
    base_vertices, base_faces = np.asarray(result.vertices, dtype=np.float64), np.asarray(result.faces, dtype=np.int64)
    used = np.unique(base_faces)
    remap = np.full(len(base_vertices), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return base_vertices[used], remap[base_faces]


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
        MeshDataError: malformed input (NaN, bad indices, no faces) or a target face count the
            topology does not allow (below the component count, above the face count); errors of
            the coarsening (e.g. a target it cannot reach) propagate with their reason.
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

    began = time.perf_counter()
    base_vertices, base_faces = _coarsen(ir_vertices, ir_faces, config.coarsen)
    timings["coarsen"] = time.perf_counter() - began

    began = time.perf_counter()
    sr = subdivide(base_vertices, base_faces, config.start_level)
    timings["subdivide"] = time.perf_counter() - began
    target = FitTarget(ir_vertices, ir_faces, pool_size=config.pool_size, seed=config.seed)
    histories: dict[str, dict[str, np.ndarray]] = {}
    for index, stage in enumerate(config.stages):
        if index > 0:
            sr = sr.refine()
        sr, record = fit_semiregular(sr, target, stage)
        name = f"fit_level{sr.level}_{stage.loss}"
        histories[name] = record.history
        timings[name] = record.seconds
    fitted_vertices = sr.vertices.copy()

    began = time.perf_counter()
    if config.project:
        sr = sr.with_vertices(project_to_surface(sr.vertices, ir_vertices, ir_faces, source).points)
    timings["project"] = time.perf_counter() - began
    problems = check_semiregular(sr)
    if problems:
        raise MeshDataError(f"remeshing produced an invalid semi-regular mesh: {'; '.join(problems)}", source)

    # back to the input coordinates; barycentric coordinates do not change under the similarity
    sr = _map_sr(sr, params.invert)
    fitted_vertices = params.invert(fitted_vertices)
    began = time.perf_counter()
    parametrization = parametrize(sr.vertices, sr.faces, mesh.vertices, mesh.faces)
    timings["parametrize"] = time.perf_counter() - began
    return RemeshResult(
        sr=sr, parametrization=parametrization, fitted_vertices=fitted_vertices,
        ir_vertices=mesh.vertices, ir_faces=mesh.faces, histories=histories, timings=timings,
        config=config.to_dict(), key=key,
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
    )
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
    return RemeshResult(
        sr=sr, parametrization=parametrization, fitted_vertices=np.asarray(arrays["fitted_vertices"]),
        ir_vertices=np.asarray(arrays["ir_vertices"]), ir_faces=ir_faces, histories=histories,
        timings=json.loads(str(arrays["timings"])), config=json.loads(str(arrays["config"])), key=str(arrays["key"]),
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
