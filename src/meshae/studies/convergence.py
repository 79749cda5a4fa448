"""Runtime and convergence speed of trained runs — Table 8.10 (§8.2.5).

Table 8.10 prints, per model on GALLOP, the seconds per training epoch and "how much higher the
training error is after 50 compared to 150 epochs" (spatial CoSMA 175 %, spectral 6 %, CCLB-AE
415 %), averages over three runs on an A100. :func:`convergence_row` computes both from a run's
per-epoch training loss and epoch times; :func:`run_history` reads them from a run's ``run.json``
(``train_loss_history`` and ``epoch_seconds_history``) or, for runs older than those keys, from the
MLflow metric history the training loop logs every epoch and the run's total ``train_seconds``
(which, for a run resumed from a checkpoint, covers only the epochs after the resume: such runs
read too fast). :func:`convergence_summary` is the table, ours beside the thesis's.

    python -m meshae.studies.convergence results/train/gallop/cosma_*/seed0-*/run.json
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
import pandas as pd

from meshae.studies.tables import DASH, MODEL_LABELS, THESIS_MODEL_IDS, format_cell, load_thesis_numbers, thesis_cell
from meshae.training.bundle import JOINT

__all__ = ["ModelHistory", "convergence_row", "run_history", "convergence_table", "convergence_summary"]

THESIS_METRICS = {"seconds_per_epoch": "train_seconds_per_epoch",
                  "loss_50_vs_last_percent": "train_mse_50_vs_150_epochs_percent"}


@dataclass(frozen=True)
class ModelHistory:
    """One model's per-epoch training loss and its mean seconds per epoch."""

    losses: list[float]
    seconds_per_epoch: float


def convergence_row(losses: Sequence[float], seconds_per_epoch: float, early: int = 50) -> dict[str, float]:
    """Seconds per epoch and ``100 · (loss[early] / loss[last] − 1)`` — Table 8.10's "MSE 50 vs 150
    epochs" when the run has 150 epochs (epochs count from 1)."""
    losses = [float(value) for value in losses]
    if not losses:
        raise ValueError("convergence_row: no training losses")
    row = {"epochs": len(losses), "seconds_per_epoch": float(seconds_per_epoch), "final_train_loss": losses[-1]}
    if len(losses) >= early:
        row[f"loss_{early}_vs_last_percent"] = 100.0 * (losses[early - 1] / losses[-1] - 1.0)
    return row


def _mlflow_history(info: Mapping, key: str) -> list[float]:
    from meshae.run.tracking import open_client

    if not info.get("run_id") or not info.get("tracking_uri"):
        raise ValueError("the run has neither train_loss_history nor an MLflow run to read it from")
    client = open_client(info["tracking_uri"])
    # a resumed run logs again the epochs after its last checkpoint: the latest value of a step counts
    latest = {m.step: m.value for m in sorted(client.get_metric_history(info["run_id"], key), key=lambda m: m.timestamp)}
    return [latest[step] for step in sorted(latest)]


def run_history(run_json: str | Path) -> dict[str, ModelHistory]:
    """``{model name: ModelHistory}`` of one run (``"joint"`` for a joint model, one per sequence
    for per-connectivity models). Without per-epoch times the run's training seconds are split
    evenly over its models and epochs."""
    path = Path(run_json)
    try:
        info = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as error:
        raise ValueError(f"{path}: not a readable run.json ({error})") from error
    histories = info.get("train_loss_history")
    if histories is None:  # runs made before run.json kept the history: MLflow's epoch metrics
        # the loop logs a joint model's loss as train_loss, a per-connectivity model's as train_loss/<sequence>
        histories = {name: _mlflow_history(info, "train_loss" if name == JOINT else f"train_loss/{name}")
                     for name in info.get("final_train_loss") or {}}
    histories = {name: list(losses) for name, losses in histories.items() if losses}
    if not histories:
        raise ValueError(f"{path}: no per-epoch training loss (closed-form model?)")
    epoch_seconds = info.get("epoch_seconds_history") or {}
    result = {}
    for name, losses in histories.items():
        times = epoch_seconds.get(name) or []
        if len(times) == len(losses) and all(t is not None for t in times):
            per_epoch = float(np.mean(times))
        else:
            per_epoch = float(info["train_seconds"]) / len(histories) / len(losses)
        result[name] = ModelHistory(losses, per_epoch)
    return result


def _label(path: str | Path) -> str:
    return f"{Path(path).parent.parent.name}/{Path(path).parent.name}"


def convergence_table(run_jsons: Sequence[str | Path], early: int = 50) -> pd.DataFrame:
    """One :func:`convergence_row` per run and model, indexed by ``<model>/<run>[/<sequence>]`` (the
    run folder's names)."""
    rows = {}
    for path in run_jsons:
        for name, history in run_history(path).items():
            key = _label(path) if name == JOINT else f"{_label(path)}/{name}"
            rows[key] = convergence_row(history.losses, history.seconds_per_epoch, early)
    return pd.DataFrame.from_dict(rows, orient="index")


def convergence_summary(runs: Mapping[str, Sequence[str | Path]], early: int = 50, thesis_table: str = "8.10",
                        setting: str = "gallop", numbers: pd.DataFrame | None = None) -> pd.DataFrame:
    """Table 8.10: per model (``{model: run.json of each seed}``) the mean ± std over its runs of
    the seconds per epoch and of the loss after ``early`` epochs against the last, each beside the
    thesis's number. A per-connectivity run counts as the sum of its models' epoch times."""
    numbers = load_thesis_numbers() if numbers is None else numbers
    rows = {}
    for model, paths in runs.items():
        per_run = [run_history(path) for path in paths]
        seconds = [sum(h.seconds_per_epoch for h in run.values()) for run in per_run]
        cells = {"runs": str(len(per_run)),
                 "epochs": "/".join(sorted({str(len(h.losses)) for run in per_run for h in run.values()}))}
        cells["seconds per epoch"] = _mean_std(seconds)
        thesis_model = THESIS_MODEL_IDS.get(model, model)
        cells["thesis (A100)"] = thesis_cell(numbers, thesis_table, setting, thesis_model, THESIS_METRICS["seconds_per_epoch"])
        percents = [convergence_row(h.losses, h.seconds_per_epoch, early).get(f"loss_{early}_vs_last_percent")
                    for run in per_run for h in run.values()]
        percents = [p for p in percents if p is not None]
        cells[f"loss after {early} epochs vs last, %"] = _mean_std(percents) if percents else DASH
        cells["thesis (50 vs 150), %"] = thesis_cell(numbers, thesis_table, setting, thesis_model,
                                                    THESIS_METRICS["loss_50_vs_last_percent"])
        rows[MODEL_LABELS.get(model, model)] = cells
    return pd.DataFrame.from_dict(rows, orient="index")


def _mean_std(values: Sequence[float]) -> str:
    return format_cell(float(np.mean(values)), float(np.std(values)) if len(values) > 1 else None)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_json", nargs="+", help="run.json files; grouped into models by their folder (<model>/<run>)")
    parser.add_argument("--early", type=int, default=50)
    parser.add_argument("--per-run", action="store_true", help="one row per run instead of the thesis-style summary")
    args = parser.parse_args(argv)
    if args.per_run:
        print(convergence_table(args.run_json, args.early).to_markdown(floatfmt=".4g"))
        return
    runs: dict[str, list[str]] = {}
    for path in args.run_json:
        runs.setdefault(Path(path).parent.parent.name, []).append(path)
    print(convergence_summary(runs, args.early).to_markdown())


if __name__ == "__main__":
    main()
