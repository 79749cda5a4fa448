"""The figures of a run, from plain arrays and data frames (no file layout here):

* :func:`loss_curve_figure` — the training loss per epoch of every trained unit (one model
  per connectivity, or the joint model with its per-connectivity terms), from the loop's
  history (:mod:`meshae.training.loop`: per-epoch dicts of ``train_loss`` and
  ``train_loss/<key>``);
* :func:`mesh_grid_figure` — rendered meshes in a grid sharing one camera, frame and colour
  scale, with a colour bar (Figs. 8.1–8.6 of the thesis: ground truth | reconstruction | error);
* :func:`error_map_figure` — that grid for chosen test shapes: per shape the ground truth, the
  reconstruction and the per-vertex squared error ``||v - v_rec||^2`` on the ground truth (its
  sum over vertices is the shape's RecErr, eq. (8.1), so the colours add up to the table's value);
* :func:`median_and_worst` — which shapes to show: the median and the worst of each group of
  the evaluation's per-shape table.

Figures are matplotlib :class:`~matplotlib.figure.Figure` objects made without pyplot (no global
state, no display); :func:`save_figure` writes one atomically.
"""

from __future__ import annotations

import re
import textwrap

from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from meshae.utils.atomic import atomic_path
from meshae.viz.render import Camera, color_map_norm, frame_of, render_mesh

__all__ = [
    "embedding_figure",
    "table_bar_figure",
    "remeshing_figure",
    "MeshPanel",
    "loss_curve_figure",
    "mesh_grid_figure",
    "error_map_figure",
    "vertex_squared_error",
    "median_and_worst",
    "save_figure",
]

ERROR_CMAP = "YlOrRd"  # pale yellow = small error, dark red = large: the eye goes to the errors


@dataclass
class MeshPanel:
    """One mesh of a grid: its geometry, optional per-vertex values and a title."""

    vertices: np.ndarray
    faces: np.ndarray
    values: np.ndarray | None = None
    title: str = ""


def loss_curve_figure(histories: Mapping[str, Sequence[Mapping[str, float]]], title: str = "training loss",
                      log_scale: bool | None = None,
                      test_curves: Mapping[str, Mapping[str, Sequence[float]]] | None = None) -> Figure:
    """Training loss against epoch, one line per unit (``{unit: history}``; the unit name is the
    sequence or ``"joint"``), and thin dashed lines for the per-key terms ``train_loss/<key>``
    of a unit trained on several connectivities. A one-epoch history (a closed-form fit) is a
    marker. ``log_scale`` (default: when every loss is positive and they span over a decade).
    ``test_curves``: ``{unit: {"epoch": [...], "test_rec_err": [...]}}`` (what
    :func:`meshae.studies.reconstruction.rec_err_curve` extracts, ``train.test_every``), drawn on a
    right-hand axis."""
    figure = Figure(figsize=(6.4, 4.0), dpi=100, layout="constrained")
    axes = figure.subplots()
    colors = [f"C{i}" for i in range(10)]
    everything = []
    for index, (unit, history) in enumerate(histories.items()):
        color = colors[index % len(colors)]
        epochs = np.arange(1, len(history) + 1)
        total = np.array([row["train_loss"] for row in history], dtype=np.float64)
        everything.append(total)
        axes.plot(epochs, total, color=color, lw=2, marker="o" if len(history) == 1 else None,
                  label=f"{unit}" if len(histories) > 1 else "train_loss")
        keys = sorted({key for row in history for key in row if key.startswith("train_loss/")})
        if len(keys) > 1:  # one key only repeats the total
            styles = ["--", ":", "-."]
            for number, key in enumerate(keys):
                term = np.array([row.get(key, np.nan) for row in history], dtype=np.float64)
                everything.append(term)
                axes.plot(epochs, term, color=color, lw=1, ls=styles[number % 3], alpha=0.8,
                          label=f"{unit}: {key.split('/', 1)[1]}" if len(histories) > 1 else key)
    values = np.concatenate(everything) if everything else np.zeros(0)
    values = values[np.isfinite(values)]
    if log_scale is None:
        log_scale = bool(values.size) and values.min() > 0 and values.max() > 10 * values.min()
    if log_scale:
        axes.set_yscale("log")
    from matplotlib.ticker import MaxNLocator

    axes.xaxis.set_major_locator(MaxNLocator(integer=True))
    if max((len(history) for history in histories.values()), default=0) == 1:
        axes.set_xlim(0.5, 1.5)  # a closed-form fit: one point per unit, not a curve
        axes.set_xticks([1])
        axes.set_xlabel("epoch (a closed-form fit is one epoch)")
    else:
        axes.set_xlabel("epoch")
    axes.set_ylabel("training loss")
    axes.set_title(title)
    axes.grid(True, which="both", alpha=0.3)
    handles, labels = axes.get_legend_handles_labels()
    test_handles, test_labels = _test_error_curves(axes, test_curves or {}, list(histories), colors)
    if handles or test_handles:
        axes.legend(handles + test_handles, labels + test_labels, fontsize="small")
    return figure


def _test_error_curves(axes, test_curves: Mapping[str, Mapping[str, Sequence[float]]], units: Sequence[str],
                       colors: Sequence[str]):
    """The test RecErr points on a right-hand axis, black squares joined by a dotted line (one
    unit) or in the unit's colour; the handles and labels for the legend."""
    measured = {unit: curve for unit, curve in test_curves.items() if curve and len(curve["epoch"])}
    if not measured:
        return [], []
    right = axes.twinx()
    lines = []
    for unit, curve in measured.items():
        color = "black" if len(measured) == 1 else colors[units.index(unit) % len(colors)]
        lines += right.plot(curve["epoch"], curve["test_rec_err"], color=color, ls=":", marker="s", ms=4,
                            label="test RecErr (eq. 8.1)" if len(measured) == 1 else f"{unit}: test RecErr")
    values = np.concatenate([np.asarray(curve["test_rec_err"], dtype=np.float64) for curve in measured.values()])
    values = values[np.isfinite(values)]
    if values.size and values.min() > 0 and values.max() > 10 * values.min():
        right.set_yscale("log")
    right.set_ylabel("test RecErr (eq. 8.1)")
    return lines, [line.get_label() for line in lines]


def _panel_size(vertex_sets: Sequence[np.ndarray], camera: Camera, width: int) -> tuple[int, int]:
    """A panel of ``width`` pixels whose height follows the meshes' extent in the camera plane
    (height / width kept in [0.4, 1.5], so a long animal or a tall beam layout is not a sliver)."""
    basis = camera.basis()
    projected = np.concatenate([np.asarray(v, dtype=np.float64).reshape(-1, 3) @ basis[:2].T for v in vertex_sets])
    extent = np.ptp(projected, axis=0)
    aspect = float(np.clip(extent[1] / max(extent[0], 1e-12), 0.4, 1.5))
    return width, max(int(round(width * aspect)), 1)


def mesh_grid_figure(
    rows: Sequence[Sequence[MeshPanel]],
    *,
    camera: Camera,
    row_titles: Sequence[str] = (),
    title: str = "",
    cmap: str = "viridis",
    vmin: float | None = None,
    vmax: float | None = None,
    colorbar_label: str = "",
    panel_width: int = 420,
    interpolation: str = "linear",
    shading: str = "smooth",
    supersample: int = 2,
) -> Figure:
    """A grid of rendered meshes (rows of :class:`MeshPanel`), all with one camera and frame so
    that positions compare, and one colour scale (``[vmin, vmax]``, default the range of all
    panels' values) with a colour bar when any panel has values (its end pointed where values
    lie beyond the scale). Panels without values are grey."""
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    rows = [list(row) for row in rows]
    n_rows, n_cols = len(rows), max((len(row) for row in rows), default=0)
    if n_rows == 0 or n_cols == 0:
        raise ValueError("mesh_grid_figure needs at least one panel")
    panels = [panel for row in rows for panel in row]
    size = _panel_size([p.vertices for p in panels], camera, panel_width)
    frame = frame_of([p.vertices for p in panels], camera, size)
    scaled = [p.values for p in panels if p.values is not None]
    low, high = color_map_norm(scaled, vmin, vmax) if scaled else (0.0, 1.0)

    dpi = 100
    header = 0.45 if title else 0.0
    bar = 0.9 if scaled else 0.0
    figure = Figure(figsize=(n_cols * size[0] / dpi + bar, n_rows * (size[1] / dpi + 0.3) + header), dpi=dpi,
                    layout="constrained")
    axes = np.asarray(figure.subplots(n_rows, n_cols, squeeze=False))
    for r, row in enumerate(rows):
        for c in range(n_cols):
            ax = axes[r, c]
            ax.set_axis_off()
            if c >= len(row):
                continue
            panel = row[c]
            image = render_mesh(panel.vertices, panel.faces, panel.values, camera=camera, size=size, frame=frame,
                                cmap=cmap, vmin=low, vmax=high, interpolation=interpolation, shading=shading,
                                supersample=supersample)
            ax.imshow(image, interpolation="none")
            ax.set_title(panel.title, fontsize="medium")
        if r < len(row_titles) and row_titles[r]:
            axes[r, 0].text(-0.02, 0.5, row_titles[r], transform=axes[r, 0].transAxes, rotation=90,
                            ha="right", va="center", fontsize="medium")
    if scaled:
        mappable = ScalarMappable(Normalize(low, high), colormaps[cmap])
        below = min(float(np.nanmin(v)) for v in scaled) < low
        above = max(float(np.nanmax(v)) for v in scaled) > high
        extend = {(False, False): "neither", (True, False): "min", (False, True): "max"}.get((below, above), "both")
        colorbar = figure.colorbar(mappable, ax=axes.ravel().tolist(), fraction=0.04, pad=0.01, shrink=0.9,
                                   extend=extend)
        colorbar.set_label(colorbar_label)
        colorbar.formatter.set_powerlimits((-2, 3))
    if title:
        figure.suptitle(title)
    return figure


def vertex_squared_error(truth: np.ndarray, reconstruction: np.ndarray) -> np.ndarray:
    """``||v - v_rec||^2`` per vertex, ``(..., n, 3) -> (..., n)``: the terms of RecErr, eq. (8.1)."""
    truth, reconstruction = np.asarray(truth, dtype=np.float64), np.asarray(reconstruction, dtype=np.float64)
    if truth.shape != reconstruction.shape:
        raise ValueError(f"ground truth {truth.shape} and reconstruction {reconstruction.shape} differ in shape")
    return ((truth - reconstruction) ** 2).sum(axis=-1)


def error_map_figure(
    truths: Sequence[np.ndarray],
    reconstructions: Sequence[np.ndarray],
    faces: np.ndarray,
    *,
    camera: Camera,
    labels: Sequence[str] = (),
    title: str = "",
    vmax: float | None = None,
    panel_width: int = 380,
    supersample: int = 2,
) -> Figure:
    """Ground truth | reconstruction | per-vertex squared error (on the ground truth), one row
    per shape of one connectivity (``faces``), on one colour scale from 0 to ``vmax``. Row
    ``labels`` name the shapes; each error panel's title gives the shape's RecErr.

    ``vmax`` defaults to the 99.5th percentile of the errors shown: squared errors are
    heavy-tailed, and a scale set by a handful of vertices (a hoof, the tip of a tail) would
    paint the rest of the shape in one colour; the colour bar's pointed end marks the clipped tail.
    """
    if len(truths) != len(reconstructions) or not len(truths):
        raise ValueError(f"need as many reconstructions as ground truths (>= 1), got {len(truths)} and {len(reconstructions)}")
    errors = [vertex_squared_error(truth, reconstruction) for truth, reconstruction in zip(truths, reconstructions)]
    if vmax is None:
        vmax = float(np.percentile(np.concatenate(errors), 99.5))
        vmax = vmax if vmax > 0 else None  # no error at all: color_map_norm picks a scale
    rows, row_titles = [], []
    for index, (truth, reconstruction, error) in enumerate(zip(truths, reconstructions, errors)):
        label = labels[index] if index < len(labels) else f"shape {index}"
        rows.append([MeshPanel(truth, faces, title="ground truth"),
                     MeshPanel(reconstruction, faces, title="reconstruction"),
                     MeshPanel(truth, faces, error, title=f"error, RecErr = {error.sum():.4g}")])
        row_titles.append(label)
    return mesh_grid_figure(rows, camera=camera, row_titles=row_titles, title=title, cmap=ERROR_CMAP, vmin=0.0,
                            vmax=vmax, colorbar_label=r"$\|v - v_{rec}\|^2$ per vertex (sum = RecErr)",
                            panel_width=panel_width, supersample=supersample)


def median_and_worst(per_shape: pd.DataFrame, by: str = "sequence", value: str = "rec_err") -> pd.DataFrame:
    """The median and the worst shape (largest ``value``) of each ``by`` group, as rows of
    ``per_shape`` with a column ``pick`` (``"median"`` / ``"worst"``). The median is the lower
    median, an actual shape; a group of one shape gives that shape twice."""
    if per_shape.empty:
        return per_shape.assign(pick=pd.Series(dtype=str))
    picks = []
    for _, group in per_shape.groupby(by, sort=False):
        ordered = group.sort_values(value, kind="stable")
        picks.append(ordered.iloc[[(len(ordered) - 1) // 2]].assign(pick="median"))
        picks.append(ordered.iloc[[-1]].assign(pick="worst"))
    return pd.concat(picks)


def remeshing_figure(ir_vertices: np.ndarray, ir_faces: np.ndarray, base_vertices: np.ndarray, base_faces: np.ndarray,
                     sr_vertices: np.ndarray, sr_faces: np.ndarray, *, camera: Camera, title: str = "",
                     panel_width: int = 340) -> Figure:
    """A remeshing at a glance (chapter 6): the irregular input | the coarse base mesh | the SR
    mesh | the input coloured by the distance of each of its vertices to the SR surface (the
    SR vertices lie on the input after the projection, so the gaps show on this side; Table
    7.1's Hausdorff takes the maximum of both directions). igl's exact point-to-surface distance."""
    import igl

    distance = np.sqrt(igl.point_mesh_squared_distance(
        np.ascontiguousarray(ir_vertices, dtype=np.float64), np.ascontiguousarray(sr_vertices, dtype=np.float64),
        np.ascontiguousarray(sr_faces, dtype=np.int64))[0])
    panels = [[
        MeshPanel(ir_vertices, ir_faces, None, f"input: {len(ir_vertices):,} V, {len(ir_faces):,} F"),
        MeshPanel(base_vertices, base_faces, None, f"base mesh: {len(base_faces)} faces"),
        MeshPanel(sr_vertices, sr_faces, None, f"SR mesh: {len(sr_faces):,} faces"),
        MeshPanel(ir_vertices, ir_faces, distance, f"input to SR surface: max {distance.max():.3g}"),
    ]]
    return mesh_grid_figure(panels, camera=camera, title=title, cmap="magma", vmin=0.0,
                            colorbar_label="distance of input vertices to the SR surface", panel_width=panel_width)


def _cell_value(cell) -> tuple[float, float]:
    """``"1.2 ± 0.3"`` → (1.2, 0.3); a number → (x, nan); "–", "not run", empty → (nan, nan); a
    partial table's run count (``"5 (1 of 3 runs)"``) is dropped."""
    text = str(cell).strip().split(" (")[0]
    parts = text.split("±")
    try:
        mean = float(parts[0])
    except ValueError:
        return np.nan, np.nan
    try:
        return mean, float(parts[1]) if len(parts) > 1 else np.nan
    except ValueError:
        return mean, np.nan


def _label_width(figure: Figure, n_groups: int) -> int:
    """Characters of a tick label that fit under one bar group (~0.09 inch per character at 10 pt)."""
    return max(6, int(figure.get_figwidth() * 0.85 / max(1, n_groups) / 0.09))


def _wrap_label(name: str, width: int) -> str:
    """``name`` on lines of at most ``width`` characters, broken after its underscores (column
    names such as ``elephant_from_beams`` have no spaces), so that neighbouring labels do not collide."""
    lines: list[str] = []
    for part in re.findall(r"[^_]+_*|_+", name):
        if lines and len(lines[-1]) + len(part) <= width:
            lines[-1] += part
        else:
            lines.append(part)
    return "\n".join(lines)


def table_bar_figure(frame: pd.DataFrame, title: str = "", value_label: str = "RecErr (eq. 8.1)") -> Figure:
    """A reconstruction table as grouped bars: one group per column (dataset / animal), one bar
    per model — ours filled with the std over seeds as error bar, the thesis's number beside it
    hatched (where it has one) — on a log axis, since errors span orders of magnitude (PCA 0.07,
    FC-AE 300). ``frame``: the table as :func:`meshae.studies.tables.assemble_table` builds it
    (index = model, columns ``<col>`` and ``<col> (thesis)``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    columns = [c for c in frame.columns if not str(c).endswith("(thesis)") and f"{c} (thesis)" in frame.columns]
    models = list(frame.index)
    legend_rows = -(-(len(models) + 1) // 3)
    figure, axis = plt.subplots(figsize=(min(14.0, max(6.0, 1.2 + 0.45 * len(models) * len(columns))),
                                         4.2 + 0.18 * legend_rows), layout="constrained")
    width = 0.8 / max(1, len(models))
    colors = plt.get_cmap("tab10")
    drawn: list[float] = []
    for m, model in enumerate(models):
        for c, column in enumerate(columns):
            x = c + (m - (len(models) - 1) / 2) * width
            ours, spread = _cell_value(frame.loc[model, column])
            thesis, _ = _cell_value(frame.loc[model, f"{column} (thesis)"])
            if np.isfinite(ours) and ours > 0:
                axis.bar(x - width / 4, ours, width / 2, color=colors(m % 10),
                         yerr=None if not np.isfinite(spread) else spread, capsize=2)
                drawn.append(ours)
            if np.isfinite(thesis) and thesis > 0:
                axis.bar(x + width / 4, thesis, width / 2, color="white", edgecolor=colors(m % 10), hatch="///")
                drawn.append(thesis)
    axis.set_xticks(range(len(columns)), [_wrap_label(str(c), _label_width(figure, len(columns))) for c in columns])
    axis.set_yscale("log")
    if drawn:  # a log bar starts at the axis floor: a decade below the smallest keeps every bar readable
        axis.set_ylim(bottom=10.0 ** (np.floor(np.log10(min(drawn))) - 1))  # (1.2 against 3.28 had been a sliver)
    axis.set_ylabel(value_label)
    axis.grid(axis="y", alpha=0.3, which="both")
    from matplotlib.patches import Patch

    handles = [Patch(color=colors(m % 10)) for m in range(len(models))]
    handles.append(Patch(facecolor="white", edgecolor="black", hatch="///"))
    labels = [str(model) for model in models] + ["thesis (hatched); ours filled, ± std over seeds"]
    # below the axes, not inside: with many models an inner legend covered the bars (fig_8_11_reduced)
    figure.legend(handles, labels, fontsize=7, ncol=3, loc="outside lower center")
    if title:  # wrapped to the figure's width: a long reduced-setting title ran off both edges (fig_8_13_reduced)
        axis.set_title(textwrap.fill(title, max(40, int(figure.get_figwidth() / 0.075))), fontsize=9)
    return figure


def embedding_figure(points: Mapping[str, np.ndarray], title: str = "", explained: Sequence[float] | None = None,
                     train_masks: Mapping[str, np.ndarray] | None = None, label_every: int = 8,
                     runs: Mapping[str, np.ndarray] | None = None) -> Figure:
    """Sequences in a joint 2-D embedding (Fig. 8.21): one polyline per sequence through its
    frames in time order, frames coloured by time step, training frames as dots and test frames
    as crosses (``train_masks``: a boolean per frame), every ``label_every``-th time step
    written beside its point. ``runs`` (an id per frame, e.g. BEAMS' simulation) draws one
    polyline per run instead (the frames of a run consecutive), colours the step within the run
    and labels only the first run's steps."""
    figure = Figure(figsize=(7.0, 5.6), layout="constrained")
    axes = figure.add_subplot()
    run_ids_of = {name: np.zeros(len(xy), int) if runs is None or name not in runs else np.asarray(runs[name])
                  for name, xy in points.items()}
    steps_of = {}
    for name, run_ids in run_ids_of.items():  # step = position within the (consecutive) run
        _, first, inverse = np.unique(run_ids, return_index=True, return_inverse=True)
        steps_of[name] = np.arange(len(run_ids)) - first[inverse]
    longest = max(int(steps.max()) + 1 for steps in steps_of.values())
    scatter = None
    for index, (name, xy) in enumerate(points.items()):
        xy, run_ids, steps = np.asarray(xy), run_ids_of[name], steps_of[name]
        for position, run in enumerate(np.unique(run_ids)):
            axes.plot(xy[run_ids == run, 0], xy[run_ids == run, 1], "-", color=f"C{index}", lw=1.0, alpha=0.7,
                      label=name if position == 0 else None)
        train = np.ones(len(xy), bool)
        if train_masks is not None and name in train_masks:
            train = np.asarray(train_masks[name], bool)
        scatter = axes.scatter(xy[train, 0], xy[train, 1], c=steps[train], cmap="viridis", vmin=0,
                               vmax=longest - 1, s=14, marker="o", edgecolors=f"C{index}", linewidths=0.6)
        if not train.all():
            axes.scatter(xy[~train, 0], xy[~train, 1], c=steps[~train], cmap="viridis", vmin=0, vmax=longest - 1,
                         s=30, marker="x")
        first_run = run_ids == run_ids[0]
        for frame in np.flatnonzero(first_run)[::label_every]:
            axes.annotate(str(steps[frame] + 1), xy[frame], fontsize=7, xytext=(3, 3), textcoords="offset points")
    if scatter is not None:
        figure.colorbar(scatter, ax=axes, label="time step")
    unit = [f" ({100 * value:.0f}% var.)" for value in explained] if explained is not None else ["", ""]
    axes.set_xlabel(f"PC 1{unit[0]}")
    axes.set_ylabel(f"PC 2{unit[1]}")
    axes.legend(loc="best", fontsize=8, title="o train, x test", title_fontsize=7)
    axes.set_title(title, fontsize=10)
    return figure


def save_figure(figure: Figure, path: str | Path, dpi: int | None = None) -> Path:
    """Write ``figure`` as PNG to ``path``, atomically (temp file + rename)."""
    with atomic_path(path) as tmp:
        figure.savefig(tmp, format="png", dpi=dpi or figure.dpi, facecolor="white")
    return Path(path)
