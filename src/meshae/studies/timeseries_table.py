"""Table 9.5 and Fig. 9.5 from the per-step errors of :func:`meshae.studies.timeseries.run_study`."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import pandas as pd

from meshae.studies.tables import DASH, MODEL_LABELS, format_cell, load_thesis_numbers, thesis_cell
from meshae.studies.timeseries import METHOD_LABELS
from meshae.utils.atomic import atomic_write_text

__all__ = ["assemble_timeseries_table", "write_timeseries_table", "figure_error_over_time", "format_parameters"]

_PARAM_NAMES = {"k": "k", "rank": "r_DMD", "tau": "τ", "d": "d", "hidden": "r_NN"}
_METHOD_ORDER = ["model", "knn", "dmd", "dmd_delay", "nn_delay"]


def format_parameters(params: dict) -> str:
    """``{"rank": 40, "tau": 2, "d": 5}`` → ``"r_DMD = 40, τ = 2, d = 5"`` as Table 9.5 prints them."""
    return ", ".join(f"{_PARAM_NAMES.get(key, key)} = {value}" for key, value in params.items())


def _parameters_cell(chosen: list[dict], s: int, scope: str, method: str) -> str:
    picks = [c for c in chosen if c["s"] == s and c["scope"] == scope and c["method"] == method]
    if not picks:
        return DASH
    texts = [format_parameters(c["params"]) for c in picks]
    if len(set(texts)) == 1:
        return texts[0] + (f" (each of {len(texts)} components)" if len(texts) > 1 else "")
    counts = pd.Series(texts).value_counts()
    return "; ".join(f"{text} ({count}×)" for text, count in counts.items())


def assemble_timeseries_table(runs: Sequence[tuple[dict, pd.DataFrame]], thesis_setting_prefix: str = "s") -> pd.DataFrame:
    """One row per (dataset, model, s, scope, method): mean ± std over training seeds and the
    NN's training runs of the mean RecErr (over components, test simulations and predicted
    steps), with the thesis's TRUCK values (Table 9.5) beside."""
    numbers = load_thesis_numbers()
    frames = []
    for payload, per_step in runs:
        frames.append(per_step.assign(dataset=payload["dataset"], model=payload["model"], run_seed=payload["seed"]))
    data = pd.concat(frames, ignore_index=True)
    chosen = {(p["dataset"], p["model"]): p["chosen"] for p, _ in runs}
    keys = ["dataset", "model", "s", "scope", "method"]
    per_run = data.groupby([*keys, "run_seed", "seed"], sort=False)[["err_true", "err_rec"]].mean().reset_index()
    rows = []
    for key, group in per_run.groupby(keys, sort=False):
        dataset, model, s, scope, method = key
        thesis_id = "cclb_ae" if method == "model" else (method if scope == "joint" else f"{method}_separate")
        setting = f"{thesis_setting_prefix}{s}"
        std_true = group["err_true"].std(ddof=0) if len(group) > 1 else None
        std_rec = group["err_rec"].std(ddof=0) if len(group) > 1 else None
        rows.append({
            "dataset": dataset, "model": MODEL_LABELS.get(model, model), "s": int(s),
            "method": METHOD_LABELS.get(method, method), "scope": scope,
            "parameters": DASH if method == "model" else _parameters_cell(chosen[(dataset, model)], int(s), scope, method),
            "to true V (eq. 9.10)": format_cell(group["err_true"].mean(), std_true),
            "(thesis)": thesis_cell(numbers, "9.5", setting, thesis_id, "pred_err_true"),
            "to reconstruction V_rec (eq. 9.11)": format_cell(group["err_rec"].mean(), std_rec),
            "(thesis) ": thesis_cell(numbers, "9.5", setting, thesis_id, "pred_err_rec"),
            "runs": len(group), "_order": (_METHOD_ORDER.index(method) if method in _METHOD_ORDER else 99,
                                           scope != "joint"),
            "mean_true": float(group["err_true"].mean()), "mean_rec": float(group["err_rec"].mean()),
        })
    table = pd.DataFrame(rows)
    table = table.sort_values(["dataset", "model", "s", "_order"], kind="stable").drop(columns="_order")
    return table.reset_index(drop=True)


def write_timeseries_table(table: pd.DataFrame, path: str | Path, title: str = "", notes: Sequence[str] = ()) -> Path:
    """``<path>`` (markdown, one block per dataset and model) and the same rows as ``.csv``."""
    path = Path(path)
    shown = table.drop(columns=["mean_true", "mean_rec"])
    lines = [f"# {title}", ""] if title else []
    for (dataset, model), block in shown.groupby(["dataset", "model"], sort=False):
        lines += [f"## {model} on {dataset}", "", block.drop(columns=["dataset", "model"]).to_markdown(index=False), ""]
    lines += [f"- {note}" for note in notes]
    atomic_write_text(path, "\n".join(lines) + "\n")
    atomic_write_text(path.with_suffix(".csv"), table.to_csv(index=False))
    return path


def figure_error_over_time(per_step: pd.DataFrame, method: str = "dmd_delay", title: str = ""):
    """Fig. 9.5: RecErr over the predicted time steps, one line per component, one column per
    ``s``; top row to the true meshes (eq. (9.10), the thesis's figure), bottom row to the model's
    reconstructions (eq. (9.11)), which separates the prediction's error from the model's.
    The joint predictor where there is one, else the separate ones."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    chosen = per_step[per_step["method"] == method]
    scope = "joint" if (chosen["scope"] == "joint").any() else "separate"
    chosen = chosen[chosen["scope"] == scope]
    inputs = sorted(chosen["s"].unique())
    figure, axes = plt.subplots(2, len(inputs), figsize=(5.2 * len(inputs), 6.6), sharey="row", squeeze=False)
    rows = (("err_true", "RecErr to true mesh (eq. 9.10)"), ("err_rec", "RecErr to reconstruction (eq. 9.11)"))
    for column, s in enumerate(inputs):
        block = chosen[chosen["s"] == s]
        for row, (metric, label) in enumerate(rows):
            axis = axes[row][column]
            for component, values in block.groupby("component", sort=False):
                curve = values.groupby("step")[metric].mean()
                axis.plot(curve.index + 1, curve.to_numpy(), marker="o", markersize=3, label=component)
            axis.grid(alpha=0.3)
            if row == 0:
                axis.set_title(f"s = {s} given steps ({scope} {METHOD_LABELS.get(method, method)})", fontsize=9)
            else:
                axis.set_xlabel("time step (t_1 = first)")
            if column == 0:
                axis.set_ylabel(label, fontsize=8)
    axes[0][-1].legend(fontsize=7)
    if title:
        figure.suptitle(title, fontsize=10)
    figure.tight_layout()
    return figure
