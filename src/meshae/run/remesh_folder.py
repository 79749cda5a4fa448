"""The remesher as a tool: a user's mesh file or folder → semi-regular meshes with reports (issue 11).

:func:`remesh_folder` takes plain arguments (input path, output folder, ``conf/remesh`` config
name), so the console script ``meshae-remesh`` (:func:`meshae.cli.remesh`) and a Snakemake rule
can both call it. For every input it writes, under ``<out>/<name>/``:

* ``<name>.sr.obj`` and ``<name>.sr.ply`` — the semi-regular (SR) mesh, for other tools (OBJ
  ASCII, PLY binary little endian, float64 coordinates, 0-based faces in PLY / 1-based in OBJ);
* ``<name>.remeshing.npz`` — our format (:func:`meshae.remesh.pipeline.save_remeshing`: the SR
  hierarchy with base mesh and patch table, the parametrization both ways, the part labels,
  histories and timings), read back with :func:`~meshae.remesh.pipeline.load_remeshing`;
* for a sequence also ``frames/<frame>.sr.obj`` / ``.sr.ply`` per frame and
  ``<name>.sr_frames.npz`` (``vertices (T, n, 3)``, ``faces``, ``frames``);
* ``report.json`` and ``report.md`` — base faces; topology per part (vertices, faces, boundary
  loops, Euler characteristic) of input and base mesh; RecErr and Hausdorff × |V_IR| as in
  Table 7.1 (:mod:`meshae.studies.remeshing`: remeshed twice IR → SR → IR with the template's
  parametrization, frames normalized into [-1, 1] together), for our SR mesh and for the
  remeshing without fitting (the base mesh subdivided and projected, the reference a fit must
  beat); the post-check of the final SR mesh; times; warnings.

``<out>/summary.json`` and ``<out>/summary.md`` list all inputs. Every file is written
atomically (:mod:`meshae.utils.atomic`).

Inputs: a mesh file (OBJ, PLY, OFF, STL), or a folder whose mesh files (and those of its
immediate subfolders, folder by folder) are grouped by connectivity: files of one folder with
the same vertex count and the same face array are the frames of one *sequence* (natural order
of the file names): its template frame is remeshed once and the SR mesh transferred to every
frame through the parametrization, as Table 7.1 does (§6.2.4). Other files are remeshed one by
one. An unreadable file or a refused remeshing is reported (status ``failed`` with the
:class:`~meshae.errors.MeshDataError` naming the file) and the other inputs go on.
"""

from __future__ import annotations

import io
import json
import re
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from meshae.errors import MeshDataError

__all__ = ["ItemReport", "remesh_folder", "load_remesh_config", "collect_inputs", "write_obj", "write_ply"]


@dataclass
class MeshInput:
    """One thing to remesh: a mesh (one file) or a sequence (several files of one connectivity)."""

    name: str
    files: list[Path]
    faces: np.ndarray
    frames: np.ndarray  # (T, n, 3)

    @property
    def is_sequence(self) -> bool:
        return len(self.files) > 1


@dataclass
class ItemReport:
    """What :func:`remesh_folder` did with one input (``report.json`` holds the full record)."""

    name: str
    files: list[str]
    status: str  # "ok" or "failed"
    error: str | None = None
    report: dict[str, Any] = field(default_factory=dict)
    out_dir: Path | None = None


# --------------------------------------------------------------------------- config


def load_remesh_config(name: str, overrides: Sequence[str] = ()):
    """The resolved :class:`~meshae.remesh.pipeline.RemeshConfig` of ``conf/remesh/<name>.yaml``
    (composed by Hydra with its ``defaults``; ``overrides`` like ``remesh.coarsen.target_faces=40``).

    Raises:
        ConfigError: no such config (the message lists the available ones) or a bad override.
    """
    from omegaconf import OmegaConf

    from meshae.remesh.pipeline import RemeshConfig
    from meshae.run.config import ConfigError, compose_config, config_dir

    folder = config_dir() / "remesh"
    available = sorted(p.stem for p in folder.glob("*.yaml"))
    if name not in available:
        raise ConfigError(f"no remesh config {name!r} in {folder}; available: {', '.join(available)}")
    cfg = compose_config([f"+remesh={name}", *overrides])
    values = OmegaConf.to_container(cfg.remesh, resolve=True)
    values.pop("table", None)
    try:
        return RemeshConfig.from_mapping(values)
    except (TypeError, ValueError) as error:
        raise ConfigError(f"conf/remesh/{name}.yaml: {error}") from error


# --------------------------------------------------------------------------- inputs


def _mesh_files(folder: Path) -> list[Path]:
    from meshae.datasets.folder import mesh_files

    return mesh_files(folder)


def collect_inputs(path: str | Path) -> tuple[list[MeshInput], list[ItemReport]]:
    """Read a mesh file or a folder (and its immediate subfolders) into inputs grouped by
    connectivity; files that cannot be read come back as failed reports."""
    from meshae.datasets.folder import natural_key, safe_name
    from meshae.datasets.readers import MESH_EXTENSIONS, read_mesh

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such file or folder")
    if path.is_file():
        folders = [(path.parent, [path])]
    else:
        folders = [(path, _mesh_files(path))]
        subfolders = sorted((p for p in path.iterdir() if p.is_dir() and not p.name.startswith(".")),
                            key=lambda p: natural_key(p.name))
        folders += [(sub, _mesh_files(sub)) for sub in subfolders]
    if not any(files for _, files in folders):
        raise MeshDataError(f"no mesh files ({', '.join(MESH_EXTENSIONS)}) in the folder or its subfolders", path)
    inputs: list[MeshInput] = []
    failed: list[ItemReport] = []
    used: set[str] = set()

    def unique(text: str) -> str:
        base = safe_name(text)
        name, k = base, 1
        while name in used:
            name, k = f"{base}_{k}", k + 1
        used.add(name)
        return name

    for folder, files in folders:
        prefix = "" if folder == path or path.is_file() else f"{folder.name}_"
        groups: dict[tuple, list[tuple[Path, Any]]] = {}
        for file in files:
            try:
                mesh = read_mesh(file)
            except MeshDataError as error:
                failed.append(ItemReport(name=unique(prefix + file.stem), files=[str(file)], status="failed", error=str(error)))
                continue
            key = (mesh.n_vertices, mesh.faces.shape[0], mesh.faces.tobytes())
            groups.setdefault(key, []).append((file, mesh))
        for members in groups.values():
            group_files = [file for file, _ in members]
            if len(members) == 1:
                name = unique(prefix + group_files[0].stem)
            else:
                name = unique(prefix + (re.sub(r"[-_.]*\d+$", "", group_files[0].stem) or folder.name))
            frames = np.stack([mesh.vertices for _, mesh in members])
            inputs.append(MeshInput(name=name, files=group_files, faces=members[0][1].faces, frames=frames))
    return inputs, failed


# --------------------------------------------------------------------------- writers


def write_obj(path: str | Path, vertices: np.ndarray, faces: np.ndarray, comment: str = "") -> Path:
    """A triangle mesh as ASCII OBJ (exact float64 round trip, 1-based faces), atomically."""
    from meshae.utils.atomic import atomic_write_text

    buffer = io.StringIO()
    for line in (comment.splitlines() if comment else []):
        buffer.write(f"# {line}\n")
    np.savetxt(buffer, np.asarray(vertices, dtype=np.float64), fmt="v %.17g %.17g %.17g")
    np.savetxt(buffer, np.asarray(faces, dtype=np.int64) + 1, fmt="f %d %d %d")
    return atomic_write_text(path, buffer.getvalue())


def write_ply(path: str | Path, vertices: np.ndarray, faces: np.ndarray, comment: str = "") -> Path:
    """A triangle mesh as binary little-endian PLY (double coordinates, int32 indices), atomically."""
    from meshae.utils.atomic import atomic_write_bytes

    vertices = np.ascontiguousarray(vertices, dtype="<f8")
    faces = np.asarray(faces, dtype=np.int64)
    records = np.empty(len(faces), dtype=[("n", "u1"), ("index", "<i4", (3,))])
    records["n"] = 3
    records["index"] = faces
    comments = "".join(f"comment {line}\n" for line in (comment.splitlines() if comment else []))
    header = (f"ply\nformat binary_little_endian 1.0\n{comments}element vertex {len(vertices)}\n"
              "property double x\nproperty double y\nproperty double z\n"
              f"element face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n")
    return atomic_write_bytes(path, header.encode("ascii") + vertices.tobytes() + records.tobytes())


# --------------------------------------------------------------------------- one input


def _error_summary(errors) -> dict[str, Any]:
    from meshae.studies.remeshing import summarize_errors

    summary = summarize_errors(errors)
    return {
        "recerr_mean": summary["error_mean"], "recerr_std": summary["error_std"], "recerr_median": summary["error_median"],
        "hausdorff_mean": summary["hausdorff_mean"], "hausdorff_x_vertices": summary["hausdorff_x_vertices"],
        "recerr_per_frame": [float(x) for x in errors.errors], "hausdorff_per_frame": [float(x) for x in errors.hausdorff],
        "frames": [int(x) for x in errors.frames],
    }


def _remesh_one(item: MeshInput, config, out_dir: Path, *, use_cache: bool, template_frame: int,
                frame_stride: int, config_name: str) -> dict[str, Any]:
    from meshae.geometry.normalize import normalize_to_unit_cube
    from meshae.remesh.pipeline import check_surface, remesh_mesh, save_remeshing, unfitted_remeshing
    from meshae.studies.remeshing import remeshing_errors
    from meshae.utils.atomic import atomic_path

    began = time.perf_counter()
    n_frames = len(item.frames)
    if not -n_frames <= template_frame < n_frames:
        raise MeshDataError(f"template frame {template_frame} out of range for {n_frames} frames", item.files[0])
    template_index = template_frame % n_frames
    source = str(item.files[template_index])
    result = remesh_mesh(item.frames[template_index], item.faces, config, source=source, use_cache=use_cache)
    remesh_seconds = time.perf_counter() - began
    unfitted = unfitted_remeshing(result, degenerate=config.degenerate, project=config.project, source=source)
    warnings = list(result.warnings)

    # Table 7.1: frames normalized into [-1, 1] together, remeshed twice with the template's parametrization
    normalized = normalize_to_unit_cube(item.frames, keep_aspect=True, method="minmax")[0]
    chosen = np.arange(0, n_frames, max(1, int(frame_stride)))
    ours = remeshing_errors(normalized, item.faces, result.sr.faces, result.parametrization, shape=item.name,
                            method="ours", frames=chosen)
    plain = remeshing_errors(normalized, item.faces, unfitted.sr.faces, unfitted.parametrization, shape=item.name,
                             method="unfitted", frames=chosen)
    ours_summary, plain_summary = _error_summary(ours), _error_summary(plain)
    if ours_summary["recerr_mean"] > plain_summary["recerr_mean"] * (1 + 1e-6) + 1e-20:  # beyond rounding
        warnings.append(f"RecErr {ours_summary['recerr_mean']:.4g} of the SR mesh is above the "
                        f"{plain_summary['recerr_mean']:.4g} of the remeshing without fitting (on the frames, not only the "
                        "template the guard compares on)")

    topology = result.diagnostics.get("topology", {})
    open_loops = sum(row["boundary_loops"] for row in topology.get("input", []))
    kept = (result.diagnostics.get("guard") or {}).get("parts_unfitted", [])
    if open_loops and kept and all(stage.w_boundary == 0 for stage in config.stages):
        warnings.append(f"the input has {open_loops} boundary loops and conf/remesh/{config_name} fits without the "
                        "boundary loss (6.9); for open parts try --set remesh.stages.chamfer.w_boundary=1 --set "
                        "remesh.stages.ot.w_boundary=1 (as conf/remesh/beams.yaml does)")

    sr_frames = result.transfer(item.frames)  # (T, n_sr, 3) in the input's coordinates
    frame_checks = [check_surface(frame, result.sr.faces) for frame in sr_frames]
    bad_frames = [(t, c) for t, c in enumerate(frame_checks) if not c.ok]
    if bad_frames and item.is_sequence:
        warnings.append(f"{len(bad_frames)} of {n_frames} transferred SR frames have degenerate faces (first: frame "
                        f"{bad_frames[0][0]} {item.files[bad_frames[0][0]].name}, {bad_frames[0][1].describe()})")

    folder = out_dir / item.name
    outputs: dict[str, Any] = {}
    comment = f"semi-regular remeshing (meshae, conf/remesh/{config_name}) of {item.files[template_index].name}"
    outputs["obj"] = str(write_obj(folder / f"{item.name}.sr.obj", result.sr.vertices, result.sr.faces, comment))
    outputs["ply"] = str(write_ply(folder / f"{item.name}.sr.ply", result.sr.vertices, result.sr.faces, comment))
    outputs["npz"] = str(save_remeshing(result, folder / f"{item.name}.remeshing.npz"))
    if item.is_sequence:
        frame_files = []
        for file, frame in zip(item.files, sr_frames):
            stem = file.stem
            write_obj(folder / "frames" / f"{stem}.sr.obj", frame, result.sr.faces, f"SR frame of {file.name}")
            write_ply(folder / "frames" / f"{stem}.sr.ply", frame, result.sr.faces, f"SR frame of {file.name}")
            frame_files.append(f"frames/{stem}.sr.obj")
        frames_path = folder / f"{item.name}.sr_frames.npz"
        with atomic_path(frames_path) as tmp:
            with open(tmp, "wb") as handle:
                np.savez_compressed(handle, vertices=sr_frames, faces=result.sr.faces,
                                    frames=np.array([f.name for f in item.files]))
        outputs["frames_npz"] = str(frames_path)
        outputs["frames"] = frame_files

    final = check_surface(result.sr.vertices, result.sr.faces)
    report = {
        "name": item.name,
        "kind": "sequence" if item.is_sequence else "mesh",
        "files": [str(f) for f in item.files],
        "template": {"frame": template_index, "file": source},
        "n_frames": n_frames,
        "config": config_name,
        "input": {"vertices": int(item.frames.shape[1]), "faces": int(len(item.faces))},
        "sr": {"level": int(result.sr.level), "base_faces": int(result.sr.n_base_faces), "vertices": int(result.sr.n_vertices),
               "faces": int(result.sr.n_faces), "zero_area_faces": int(len(final.zero_area)),
               "nan_normal_faces": int(len(final.nan_normals)),
               "frames_with_degenerate_faces": [int(t) for t, _ in bad_frames]},
        "topology": topology,
        "errors": {"protocol": "Table 7.1: RecErr (eq. 8.1, sum over input vertices of squared distances) and "
                               "Hausdorff d_H x |V_IR| after IR -> SR -> IR with the template's parametrization, "
                               "frames normalized into [-1, 1] together (min-max, aspect kept)",
                   "ours": ours_summary, "unfitted": plain_summary},
        "post_check": result.diagnostics.get("post_check", {}),
        "guard": result.diagnostics.get("guard"),
        "coarsen": result.diagnostics.get("coarsen", {}),
        "timings": {**{k: float(v) for k, v in result.timings.items()}, "remesh_call": remesh_seconds,
                    "total": time.perf_counter() - began},
        "warnings": warnings,
        "outputs": outputs,
        "remeshing_key": result.key,
        "resolved_config": result.config,
    }
    return report


def _report_markdown(report: dict[str, Any]) -> str:
    ours, plain = report["errors"]["ours"], report["errors"]["unfitted"]
    lines = [
        f"# Remeshing of {report['name']} ({report['kind']}, {report['n_frames']} frame{'s' if report['n_frames'] != 1 else ''})",
        "",
        f"- input: {report['input']['vertices']} vertices, {report['input']['faces']} faces "
        f"({', '.join(Path(f).name for f in report['files'][:5])}{', ...' if len(report['files']) > 5 else ''})",
        f"- SR mesh: {report['sr']['base_faces']} base faces, level {report['sr']['level']}, "
        f"{report['sr']['vertices']} vertices, {report['sr']['faces']} faces; zero-area faces "
        f"{report['sr']['zero_area_faces']}, NaN normals {report['sr']['nan_normal_faces']}",
        f"- config: conf/remesh/{report['config']}.yaml; time {report['timings']['total']:.1f} s "
        f"(remeshing {report['timings']['remesh_call']:.1f} s)",
        "",
        "| | RecErr mean ± std | median | Hausdorff × \\|V_IR\\| |",
        "|---|---|---|---|",
        f"| SR mesh | {ours['recerr_mean']:.4g} ± {ours['recerr_std']:.2g} | {ours['recerr_median']:.4g} | {ours['hausdorff_x_vertices']:.4g} |",
        f"| without fitting | {plain['recerr_mean']:.4g} ± {plain['recerr_std']:.2g} | {plain['recerr_median']:.4g} | {plain['hausdorff_x_vertices']:.4g} |",
        "",
        "Topology per part (input → base mesh):",
        "",
        "| part | input: components, V, F, boundary loops, χ | base: components, V, F, boundary loops, χ |",
        "|---|---|---|",
    ]
    topology = report.get("topology") or {}
    rows_in, rows_base = topology.get("input", []), topology.get("base", [])
    for part in sorted({r["part"] for r in rows_in} | {r["part"] for r in rows_base}):
        def cell(rows):
            chosen = [r for r in rows if r["part"] == part]
            return (f"{len(chosen)}, {sum(r['vertices'] for r in chosen)}, {sum(r['faces'] for r in chosen)}, "
                    f"{sum(r['boundary_loops'] for r in chosen)}, {sum(r['euler'] for r in chosen)}")
        lines.append(f"| {part} | {cell(rows_in)} | {cell(rows_base)} |")
    lines += ["", "Warnings:" if report["warnings"] else "Warnings: none", ""]
    lines += [f"- {w}" for w in report["warnings"]]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- the tool


def remesh_folder(
    input_path: str | Path,
    out_dir: str | Path,
    config: str = "default",
    *,
    overrides: Sequence[str] = (),
    use_cache: bool = True,
    template_frame: int = 0,
    frame_stride: int = 1,
) -> list[ItemReport]:
    """Remesh a mesh file or a folder of meshes to SR meshes with reports (module docstring).

    Args:
        input_path: a mesh file (OBJ/PLY/OFF/STL) or a folder of them.
        out_dir: where ``<name>/`` per input and ``summary.{json,md}`` are written.
        config: name of ``conf/remesh/<config>.yaml``.
        overrides: Hydra overrides of the composed config (``remesh.coarsen.target_faces=40``).
        use_cache: reuse remeshings cached by content (``meshae.paths.cache_dir() / "remesh"``).
        template_frame: the frame of a sequence that is remeshed (others are transferred).
        frame_stride: evaluate every k-th frame of a sequence (errors only; all frames are written).

    Returns:
        One :class:`ItemReport` per input (failed ones with their error).

    Raises:
        FileNotFoundError: ``input_path`` does not exist.
        MeshDataError: a folder without mesh files.
        ConfigError: an unknown config name or a bad override.
    """
    from meshae.utils.atomic import atomic_write_text

    remesh_config = load_remesh_config(config, overrides)
    out_dir = Path(out_dir)
    inputs, reports = collect_inputs(input_path)
    for item in inputs:
        try:
            report = _remesh_one(item, remesh_config, out_dir, use_cache=use_cache, template_frame=template_frame,
                                 frame_stride=frame_stride, config_name=config)
        except MeshDataError as error:
            reports.append(ItemReport(name=item.name, files=[str(f) for f in item.files], status="failed", error=str(error)))
            continue
        folder = out_dir / item.name
        atomic_write_text(folder / "report.json", json.dumps(report, indent=1))
        atomic_write_text(folder / "report.md", _report_markdown(report))
        reports.append(ItemReport(name=item.name, files=report["files"], status="ok", report=report, out_dir=folder))
    _write_summary(reports, out_dir, input_path, config)
    return reports


def _write_summary(reports: list[ItemReport], out_dir: Path, input_path, config: str) -> None:
    from meshae.utils.atomic import atomic_write_text

    rows = []
    for item in reports:
        row: dict[str, Any] = {"name": item.name, "files": item.files, "status": item.status, "error": item.error}
        if item.status == "ok":
            r = item.report
            row.update(kind=r["kind"], n_frames=r["n_frames"], base_faces=r["sr"]["base_faces"],
                       recerr=r["errors"]["ours"]["recerr_mean"], recerr_unfitted=r["errors"]["unfitted"]["recerr_mean"],
                       hausdorff_x_vertices=r["errors"]["ours"]["hausdorff_x_vertices"],
                       seconds=r["timings"]["total"], warnings=len(r["warnings"]), report=str(item.out_dir / "report.md"))
        rows.append(row)
    atomic_write_text(out_dir / "summary.json", json.dumps({"input": str(input_path), "config": config, "items": rows}, indent=1))
    lines = [f"# meshae-remesh: {input_path} (conf/remesh/{config}.yaml)", "",
             "| input | kind | frames | base faces | RecErr | RecErr without fitting | Hausdorff × \\|V\\| | time (s) | warnings | status |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for row in rows:
        if row["status"] == "ok":
            lines.append(f"| [{row['name']}]({row['name']}/report.md) | {row['kind']} | {row['n_frames']} | {row['base_faces']} | "
                         f"{row['recerr']:.4g} | {row['recerr_unfitted']:.4g} | {row['hausdorff_x_vertices']:.4g} | "
                         f"{row['seconds']:.1f} | {row['warnings']} | ok |")
        else:
            lines.append(f"| {row['name']} | | | | | | | | | failed: {row['error']} |")
    atomic_write_text(out_dir / "summary.md", "\n".join(lines) + "\n")


def run_folder_job(smk) -> None:
    """Body of ``workflow/scripts/remesh_folder.py``: :func:`remesh_folder` of the job's folder and
    config into the folder of its outputs, everything logged to the job's log; fails when an
    input failed (the summary names it)."""
    import logging

    from meshae.run.snakemake_job import job_scope

    with job_scope(smk):
        out_dir = Path(smk.output.json).parent
        reports = remesh_folder(smk.params.folder, out_dir, smk.params.config_name)
        failed = [item for item in reports if item.status == "failed"]
        for item in failed:
            logging.getLogger("meshae.remesh").error("%s", item.error)
        if failed:
            raise SystemExit(f"remesh_folder: {len(failed)} of {len(reports)} inputs failed (see {out_dir / 'summary.md'})")
