"""Table 7.1: the remeshing error of the semi-regular remeshing pipeline (§7.2.3).

The error is measured "between the vertices of the original mesh and the projected
semi-regular vertices onto the irregular mesh" after remeshing twice: every irregular frame
is remeshed to the SR connectivity (the template's parametrization ``sr_on_ir``, §6.2.4) and
back to the irregular connectivity (``ir_on_sr``, irregular vertex → closest point on the SR
template surface). Per frame, on meshes normalized to [-1, 1]:

* the vertex-wise error is RecErr, eq. (8.1): the *sum* over irregular vertices of the squared
  distances (§7.2.3: "adding up the vertex-wise squared errors for a shape");
* the Hausdorff distance ``d_H(M_IR, M_SR)`` (eq. 2.5, vertices to the other surface, both
  ways) times ``|V_IR|``.

The table reports, per shape, the mean ± standard deviation and the median over the frames of
the vertex-wise error and the mean over the frames of the scaled Hausdorff distance (for
component datasets, component-wise values averaged). The same numbers are computed for the
original authors' SR frames (``shared/data/gallop/semiregular``) with the parametrization back
to the irregular mesh obtained the same way, by projecting the irregular template's vertices
onto their SR template frame, so that both are measured alike.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
import pandas as pd

from meshae.geometry.metrics import hausdorff_distance, reconstruction_error
from meshae.geometry.normalize import minmax_params, normalize_to_unit_cube
from meshae.remesh.parametrize import Parametrization, parametrize, sr_to_ir, transfer_to_frames
from meshae.studies.tables import load_thesis_numbers, write_table

# Our stand-in datasets and the thesis row they stand in for (shown in brackets).
THESIS_STAND_INS = {"beams": "truck"}

__all__ = [
    "RemeshingErrors",
    "normalized_frames",
    "remeshing_errors",
    "reference_sr_errors",
    "summarize_errors",
    "table_7_1",
    "shape_errors",
    "write_table_7_1",
]


@dataclass(frozen=True)
class RemeshingErrors:
    """Per-frame errors of one shape remeshed twice (IR → SR → IR).

    Attributes:
        shape: e.g. ``"horse"``.
        method: ``"ours"`` or ``"authors"`` (the original SR meshes).
        errors: ``(T,)`` RecErr (sum over irregular vertices of squared distances).
        hausdorff: ``(T,)`` Hausdorff distance between irregular and SR frame.
        n_ir_vertices: ``|V_IR|``.
        frames: indices of the evaluated frames.
    """

    shape: str
    method: str
    errors: np.ndarray
    hausdorff: np.ndarray
    n_ir_vertices: int
    frames: np.ndarray


def normalized_frames(sequence) -> np.ndarray:
    """Frames of a sequence in the [-1, 1] coordinates Table 7.1 is measured in (§8.1).

    GALLOP sequences carry Sumner's global ``norm_min`` / ``norm_max`` (and the factor to
    Sumner's coordinates); other sequences get a min-max normalization over all their frames.
    """
    frames = np.asarray(sequence.vertices, dtype=np.float64)
    info = getattr(sequence, "info", {}) or {}
    if info.get("norm_min") is not None and info.get("norm_max") is not None:
        scale = info.get("scale_to_sumner") or 1.0
        return minmax_params(float(info["norm_min"]), float(info["norm_max"])).apply(frames * float(scale))
    return normalize_to_unit_cube(frames, keep_aspect=True, method="minmax")[0]


def remeshing_errors(
    ir_frames: np.ndarray,
    ir_faces: np.ndarray,
    sr_faces: np.ndarray,
    parametrization: Parametrization,
    *,
    shape: str = "",
    method: str = "ours",
    frames: Sequence[int] | None = None,
) -> RemeshingErrors:
    """Errors of remeshing twice with a template parametrization, for the chosen ``frames``."""
    ir_frames = np.asarray(ir_frames, dtype=np.float64)
    index = np.arange(len(ir_frames)) if frames is None else np.asarray(frames, dtype=np.int64)
    ir_selected = ir_frames[index]
    sr_frames = transfer_to_frames(parametrization, ir_selected)
    return _errors(ir_selected, ir_faces, sr_frames, sr_faces, parametrization, shape, method, index)


def reference_sr_errors(
    ir_frames: np.ndarray,
    ir_faces: np.ndarray,
    sr_frames: np.ndarray,
    sr_faces: np.ndarray,
    *,
    template_frame: int = 0,
    template: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    shape: str = "",
    frames: Sequence[int] | None = None,
) -> RemeshingErrors:
    """Errors for given SR frames (e.g. the authors'), frame-aligned with the irregular ones.

    The way back is built as for our remeshing: the irregular template's vertices are projected
    onto the SR template (barycentric on the closest SR face). The templates are the frames
    ``template_frame`` of both, or ``template = (ir_vertices, sr_vertices, sr_faces)`` given
    explicitly (e.g. the reference pose and the authors' SR of it, whose vertex order must be
    that of the SR frames; ``sr_faces`` may list the same faces in another order).
    """
    ir_frames = np.asarray(ir_frames, dtype=np.float64)
    sr_frames = np.asarray(sr_frames, dtype=np.float64)
    if len(ir_frames) != len(sr_frames):
        raise ValueError(f"reference_sr_errors: {len(ir_frames)} irregular but {len(sr_frames)} SR frames")
    if template is None:
        parametrization = parametrize(sr_frames[template_frame], sr_faces, ir_frames[template_frame], ir_faces)
    else:
        ir_template, sr_template, sr_template_faces = template
        if np.asarray(sr_template).shape != sr_frames.shape[1:]:
            raise ValueError(f"reference_sr_errors: SR template has shape {np.asarray(sr_template).shape}, "
                             f"SR frames have {sr_frames.shape[1:]}")
        parametrization = parametrize(sr_template, sr_template_faces, ir_template, ir_faces)
    index = np.arange(len(ir_frames)) if frames is None else np.asarray(frames, dtype=np.int64)
    return _errors(ir_frames[index], ir_faces, sr_frames[index], sr_faces, parametrization, shape, "authors", index)


def _errors(ir_frames, ir_faces, sr_frames, sr_faces, parametrization, shape, method, index) -> RemeshingErrors:
    back = sr_to_ir(parametrization, sr_frames)
    errors = np.asarray(reconstruction_error(ir_frames, back), dtype=np.float64)
    hausdorff = np.array([
        hausdorff_distance(ir, ir_faces, sr, sr_faces, method="surface") for ir, sr in zip(ir_frames, sr_frames)
    ])
    return RemeshingErrors(shape, method, errors, hausdorff, int(ir_frames.shape[1]), index)


def summarize_errors(result: RemeshingErrors) -> dict[str, float]:
    """Mean, std and median over frames of RecErr; mean Hausdorff and Hausdorff × |V_IR|."""
    return {
        "shape": result.shape,
        "method": result.method,
        "n_ir_vertices": result.n_ir_vertices,
        "n_frames": int(len(result.errors)),
        "error_mean": float(np.mean(result.errors)),
        "error_std": float(np.std(result.errors)),
        "error_median": float(np.median(result.errors)),
        "hausdorff_mean": float(np.mean(result.hausdorff)),
        "hausdorff_x_vertices": float(np.mean(result.hausdorff) * result.n_ir_vertices),
    }


def _average_components(rows: Sequence[Mapping]) -> dict[str, float]:
    """Component-wise values averaged (Table 7.1, car datasets); |V_IR| as a range."""
    keys = ["error_mean", "error_std", "error_median", "hausdorff_mean", "hausdorff_x_vertices"]
    merged = {key: float(np.mean([row[key] for row in rows])) for key in keys}
    sizes = [int(row["n_ir_vertices"]) for row in rows]
    merged["n_ir_vertices"] = f"{min(sizes)} to {max(sizes)}" if min(sizes) != max(sizes) else sizes[0]
    merged["n_frames"] = int(np.sum([row["n_frames"] for row in rows]))
    return merged


def table_7_1(
    summaries: Sequence[Mapping], groups: Mapping[str, Sequence[str]] | None = None
) -> pd.DataFrame:
    """Table 7.1 beside the thesis values.

    Args:
        summaries: :func:`summarize_errors` outputs for ``method`` "ours" and optionally "authors".
        groups: rows that average several shapes (e.g. ``{"beams": [component names]}``).
    """
    numbers = load_thesis_numbers()
    numbers = numbers[numbers["table"] == "7.1"]
    groups = dict(groups or {})
    grouped = {shape for members in groups.values() for shape in members}
    by_key = {(s["shape"], s["method"]): s for s in summaries}
    shapes = [s for s in dict.fromkeys(row["shape"] for row in summaries) if s not in grouped]
    records = []

    def cell(summary: Mapping | None) -> tuple[str, str, str]:
        if summary is None:
            return "–", "–", "–"
        return (
            f"{summary['error_mean']:.3g} ± {summary['error_std']:.2g}",
            f"{summary['error_median']:.3g}",
            f"{summary['hausdorff_x_vertices']:.1f}",
        )

    def thesis(setting: str) -> tuple[str, str]:
        stand_in = THESIS_STAND_INS.get(setting)
        rows = numbers[numbers["setting"] == (stand_in or setting)]
        err = rows[rows["metric"] == "vertex_wise_error"]
        haus = rows[rows["metric"] == "hausdorff"]
        err_text = "–" if err.empty else f"{err.iloc[0]['value']} ± {err.iloc[0]['std']} (median {err.iloc[0]['median']})"
        haus_text = "–" if haus.empty else str(haus.iloc[0]["value"])
        if stand_in and not err.empty:
            err_text, haus_text = f"{err_text} [{stand_in.upper()}]", f"{haus_text} [{stand_in.upper()}]"
        return err_text, haus_text

    entries = [(shape, {m: by_key.get((shape, m)) for m in ("ours", "authors")}) for shape in shapes]
    for name, members in groups.items():
        per_method = {}
        for method in ("ours", "authors"):
            found = [by_key[(m, method)] for m in members if (m, method) in by_key]
            per_method[method] = _average_components(found) if found else None
        entries.append((name, per_method))
    for shape, per_method in entries:
        ours, authors = per_method["ours"], per_method["authors"]
        any_summary = ours or authors
        err, median, haus = cell(ours)
        a_err, a_median, a_haus = cell(authors)
        t_err, t_haus = thesis(shape)
        records.append({
            "shape": shape, "|V_IR|": any_summary["n_ir_vertices"], "frames": any_summary["n_frames"],
            "error (ours)": err, "median (ours)": median, "Hausdorff×|V| (ours)": haus,
            "error (authors' SR)": a_err, "median (authors' SR)": a_median, "Hausdorff×|V| (authors' SR)": a_haus,
            "error (thesis)": t_err, "Hausdorff×|V| (thesis)": t_haus,
        })
    return pd.DataFrame.from_records(records).set_index("shape")


def write_table_7_1(frame: pd.DataFrame, out_dir, notes: Sequence[str] = ()) -> tuple:
    """Write ``table_7_1.csv`` / ``.md`` (atomic) with the notes under the table."""
    return write_table(frame, out_dir, "table_7_1", title="Table 7.1: remeshing errors (remeshed twice, [-1,1] coordinates)", notes=notes)


def shape_errors(
    frames: np.ndarray, faces: np.ndarray, result, *, shape: str, frames_index: Sequence[int],
    authors: tuple[np.ndarray, np.ndarray, tuple | None] | None = None, template_frame: int = 0,
    derived_frames: bool = False,
) -> dict:
    """Table 7.1's per-frame errors of one shape as a JSON-ready dict: ``ours`` (the remeshing
    ``result`` of its template, transferred to ``frames``) and, given ``authors = (sr_frames,
    sr_faces, template)``, the authors' SR frames measured alike (``template`` as in
    :func:`reference_sr_errors`; ``None``: their frame ``template_frame``)."""
    records = {"ours": remeshing_errors(frames, faces, result.sr.faces, result.parametrization,
                                        shape=shape, method="ours", frames=frames_index)}
    if authors is not None:
        sr_frames, sr_faces, template = authors
        records["authors"] = reference_sr_errors(frames, faces, sr_frames, sr_faces, template_frame=template_frame,
                                                 template=template, shape=shape, frames=frames_index)
    payload = {
        method: {**summarize_errors(r), "errors": r.errors.tolist(), "hausdorff": r.hausdorff.tolist(),
                 "frames": r.frames.tolist()}
        for method, r in records.items()
    }
    payload["ours"].update(n_base_faces=int(result.sr.n_base_faces), n_sr_vertices=int(result.sr.n_vertices),
                           timings=dict(result.timings))
    payload["derived_frames"] = bool(derived_frames)
    return payload
