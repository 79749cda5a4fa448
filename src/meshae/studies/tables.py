"""Thesis-style result tables: rows = models, columns = datasets (or settings), cells
"mean ± std over seeds" of the per-run mean RecErr, each beside the thesis's own number.

The thesis's numbers live in one data file, ``thesis_numbers.csv`` beside this module (columns
``table, section, setting, model, metric, value, std, median, scale, note``; ``scale`` says the
printed value is the error times that factor, e.g. 100 for Table 8.5). Models the thesis
reports but this run did not train appear as rows with "not run"; models without a thesis
number (PCA, the FC-AE) show "–" in the thesis column.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
import pandas as pd

from meshae.utils.atomic import atomic_write_text

__all__ = ["load_thesis_numbers", "thesis_cell", "format_cell", "assemble_table", "write_table", "MODEL_LABELS",
           "THESIS_MODEL_IDS"]

DASH = "–"
NOT_RUN = "not run"

MODEL_LABELS = {
    "pca": "PCA", "fc_ae": "FC-AE", "coma": "CoMA", "neural3dmm": "Neural3DMM",
    "subdivnet": "SubdivNet", "meshconv": "MeshConv", "spatial_cosma": "Spatial CoSMA",
    "spectral_cosma": "Spectral CoSMA", "spatial_cosma_rl3": "Spatial CoSMA rl=3",
    "spectral_cosma_rl3": "Spectral CoSMA rl=3", "cclb_ae": "CCLB-AE",
    "patch_pca": "Patch PCA (joint)", "patch_fc_ae": "Patch FC-AE (joint)",
    "cosma_spatial": "Spatial CoSMA", "cosma_spectral": "Spectral CoSMA", "coma_syn": "CoMA",
    "cosma_spectral_scaled": "Spectral CoSMA, unit-RMS patches (ours)", "cclb_ae_syn": "CCLB-AE", "cclb_ae_unsupervised": "unsupervised CCLB-AE", "global_pooling": "global pooling",
    "cclb_ae_unsupervised_true_maps": "unsupervised CCLB-AE's training with the true maps (control)",
    "cclb_ae_unsupervised_true_pooling": "unsupervised CCLB-AE, true maps in the pooling only (control)",
    "cclb_ae_unsupervised_true_targets": "unsupervised CCLB-AE, true loss targets only (control)",
    "cclb_ae_unsupervised_fine_maps": "unsupervised CCLB-AE, ZoomOut to k = 300 (ours)",
    "cclb_ae_unsupervised_deformed_maps": "unsupervised CCLB-AE, ZoomOut to k = 300 + deformation refinement (ours)",
    "cclb_ae_unsupervised_deformed_k100_maps": "unsupervised CCLB-AE, ZoomOut to k = 100 + deformation refinement (ours)",
    "cclb_ae_unsupervised_xyz_maps": "unsupervised CCLB-AE, coordinates among the map descriptors (ours)",
    "cclb_ae_unsupervised_reverse_maps": "unsupervised CCLB-AE, reversed ZoomOut (ours)",
    "cclb_ae_unsupervised_xyz_reverse_maps": "unsupervised CCLB-AE, coordinates among the descriptors + reversed ZoomOut (ours)",
    "cclb_ae_template_ops": "CCLB-AE (template operators)", "cclb_ae_beams": "CCLB-AE",
    "cclb_ae_torch_adam": "CCLB-AE, torch's Adam (beta2 = 0.999)",
    "coma_batch16": "CoMA, the paper's batch 16", "coma_lr_decay": "CoMA, lr x 0.99 per epoch",
    "neural3dmm_constant_lr": "Neural3DMM, constant lr", "neural3dmm_batch16": "Neural3DMM, the authors' batch 16",
    "neural3dmm_batch16_constant_lr": "Neural3DMM, batch 16, constant lr", "subdivnet_batch16": "SubdivNet, batch 16",
    "cclb_ae_no_rec_loss": "CCLB-AE w/o reconstruction loss", "global_pooling_supervised": "w/o spectral pooling",
    **{f"cclb_k2_{k2}": f"CCLB-AE k2 = {k2}, F = {1040 // k2}" for k2 in (1, 5, 10, 20, 26, 40, 52, 65)},
    **{f"cosma_{kind}_{variant}": f"{kind.capitalize()} CoSMA {label}" for kind in ("spatial", "spectral")
       for variant, label in (("no_sa", "w/o surface-aware loss"), ("k4", "K = 4"), ("c8", "2^3 and 2^4 channels"),
                              ("hr8", "hr_p = 8"))},
}
# our model names whose thesis rows carry another id in thesis_numbers.csv
THESIS_MODEL_IDS = {"cosma_spatial": "spatial_cosma", "cosma_spectral": "spectral_cosma", "coma_syn": "coma",
                    "cclb_ae_syn": "cclb_ae", "cclb_ae_unsupervised": "cclb_ae", "cclb_ae_template_ops": "cclb_ae",
                    "cclb_ae_beams": "cclb_ae", "cclb_ae_unsupervised_fine_maps": "cclb_ae",
                    "cclb_ae_unsupervised_deformed_maps": "cclb_ae", "cclb_ae_unsupervised_deformed_k100_maps": "cclb_ae",
                    "cclb_ae_unsupervised_xyz_maps": "cclb_ae", "cclb_ae_unsupervised_xyz_reverse_maps": "cclb_ae",
                    "cclb_ae_unsupervised_reverse_maps": "cclb_ae", "coma_batch16": "coma", "coma_lr_decay": "coma",
                    "neural3dmm_constant_lr": "neural3dmm", "neural3dmm_batch16": "neural3dmm",
                    "neural3dmm_batch16_constant_lr": "neural3dmm", "subdivnet_batch16": "subdivnet"}


def load_thesis_numbers() -> pd.DataFrame:
    """All numbers transcribed from the thesis, one row per (table, setting, model, metric)."""
    with resources.files("meshae.studies").joinpath("thesis_numbers.csv").open() as handle:
        # value/std as text: the cells show the digits exactly as the thesis prints them ("1.0")
        numbers = pd.read_csv(handle, dtype={"table": str, "section": str, "value": str, "std": str, "median": str})
    duplicated = numbers.duplicated(["table", "setting", "model", "metric"])
    if duplicated.any():
        raise ValueError(f"thesis_numbers.csv repeats entries: {numbers[duplicated].to_dict('records')}")
    return numbers


def format_cell(mean: float, std: float | None, digits: int = 3) -> str:
    """``"mean ± std"`` with ``digits`` significant digits (std with two)."""
    if std is None or not np.isfinite(std):
        return f"{mean:.{digits}g}"
    return f"{mean:.{digits}g} ± {std:.2g}"


def thesis_cell(numbers: pd.DataFrame, table: str, setting: str | None, model: str, metric: str = "rec_err") -> str:
    """The thesis's ``value ± std`` as printed there, or "–" where it has none."""
    if setting is None:
        return DASH
    hit = numbers[(numbers["table"] == table) & (numbers["setting"] == setting)
                  & (numbers["model"] == model) & (numbers["metric"] == metric)]
    if hit.empty:
        return DASH
    row = hit.iloc[0]
    return row["value"] if pd.isna(row["std"]) else f"{row['value']} ± {row['std']}"


def assemble_table(
    summaries: Sequence[Mapping],
    table: str,
    columns: Sequence[str],
    models: Sequence[str],
    thesis_columns: Mapping[str, str | None] | None = None,
    scale: float = 1.0,
    include_thesis_models: bool = True,
    numbers: pd.DataFrame | None = None,
) -> pd.DataFrame:
    """The table as a DataFrame (index = model labels), cells as strings.

    Args:
        summaries: one per run, ``{"model", "seed", "groups": {column: {"mean", ...}}}``
            (the ``summary.json`` that :func:`meshae.run.evaluate` writes).
        table: thesis table id, e.g. ``"8.5"`` (selects the thesis numbers).
        columns: report groups to show, in order (e.g. ``["horse", "camel", "elephant"]``).
        models: our models, in row order.
        thesis_columns: our column → the thesis's setting name (identity by default; None = no
            thesis counterpart).
        scale: multiply our errors by this before printing (the thesis prints SYN ×100).
        include_thesis_models: add rows for models the thesis reports in this table that we did
            not run.
    """
    numbers = load_thesis_numbers() if numbers is None else numbers
    thesis_columns = dict(thesis_columns or {})
    setting_of = {column: thesis_columns.get(column, column) for column in columns}
    rows = list(models)
    if include_thesis_models:
        settings = {s for s in setting_of.values() if s is not None}
        reported = numbers[(numbers["table"] == table) & numbers["setting"].isin(settings)]["model"]
        ours = {THESIS_MODEL_IDS.get(m, m) for m in rows}
        rows += [m for m in dict.fromkeys(reported) if m not in ours]
    records = []
    for model in rows:
        record: dict[str, str | int] = {"model": MODEL_LABELS.get(model, model)}
        runs = [s for s in summaries if s["model"] == model]
        record["seeds"] = len({s["seed"] for s in runs})
        counts = {column: sum(column in s.get("groups", {}) for s in runs) for column in columns}
        for column in columns:
            values = [float(s["groups"][column]["mean"]) * scale for s in runs if column in s.get("groups", {})]
            if model not in models:
                record[column] = NOT_RUN
            elif not values:
                record[column] = DASH
            else:
                record[column] = format_cell(float(np.mean(values)), float(np.std(values)) if len(values) > 1 else None)
                if len(values) < max(counts.values()):  # a partial table: this cell rests on fewer runs
                    record[column] += f" ({len(values)} of {max(counts.values())} runs)"
            record[f"{column} (thesis)"] = thesis_cell(numbers, table, setting_of[column], THESIS_MODEL_IDS.get(model, model))
        records.append(record)
    return pd.DataFrame.from_records(records).set_index("model")


def write_table(
    frame: pd.DataFrame, out_dir: str | Path, name: str, title: str = "", notes: Sequence[str] = ()
) -> tuple[Path, Path]:
    """Write ``<out_dir>/<name>.csv`` and ``<out_dir>/<name>.md`` atomically."""
    out_dir = Path(out_dir)
    csv_path = atomic_write_text(out_dir / f"{name}.csv", frame.to_csv())
    lines = [f"# {title or name}", "", frame.to_markdown(), ""]
    lines += [f"- {note}" for note in notes]
    md_path = atomic_write_text(out_dir / f"{name}.md", "\n".join(lines).rstrip() + "\n")
    return csv_path, md_path
