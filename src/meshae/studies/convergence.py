"""Runtime and convergence speed of trained runs — the two columns of Table 8.10 (§8.2.5).

Table 8.10 prints, per model on GALLOP, the seconds per training epoch and "how much higher the
training error is after 50 compared to 150 epochs" (spatial CoSMA 175 %, spectral 6 %, CCLB-AE
415 %). :func:`convergence_row` computes both from a run's per-epoch training loss and its
training time; :func:`run_history` reads them from a run's ``run.json`` (``train_loss_history``,
written since that key exists) or, for older runs, from the MLflow metric history the training
loop logs every epoch.

    python -m meshae.studies.convergence results/train/gallop/cosma_*/seed0-*/run.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Mapping, Sequence

import pandas as pd

from meshae.training.bundle import JOINT

__all__ = ["convergence_row", "run_history", "convergence_table"]


def convergence_row(losses: Sequence[float], seconds: float, early: int = 50) -> dict[str, float]:
    """Seconds per epoch and ``100 · (loss[early] / loss[last] − 1)`` — Table 8.10's "MSE 50 vs 150
    epochs" when the run has 150 epochs (epochs count from 1)."""
    losses = [float(value) for value in losses]
    if not losses:
        raise ValueError("convergence_row: no training losses")
    row = {"epochs": len(losses), "seconds_per_epoch": float(seconds) / len(losses), "final_train_loss": losses[-1]}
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


def run_history(run_json: str | Path) -> tuple[dict[str, list[float]], float]:
    """``{model name: per-epoch training loss}`` of one run (``"joint"`` for a joint model, one per
    sequence for per-connectivity models) and the run's training seconds (all its models)."""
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
    return histories, float(info["train_seconds"])


def convergence_table(run_jsons: Sequence[str | Path], early: int = 50) -> pd.DataFrame:
    """One :func:`convergence_row` per run and model, indexed by ``<model>/<run>[/<sequence>]`` (the
    run folder's names); a per-connectivity run's seconds are split evenly over its models."""
    rows = {}
    for path in run_jsons:
        histories, seconds = run_history(path)
        label = f"{Path(path).parent.parent.name}/{Path(path).parent.name}"
        for name, losses in histories.items():
            key = label if name == JOINT else f"{label}/{name}"
            rows[key] = convergence_row(losses, seconds / len(histories), early)
    return pd.DataFrame.from_dict(rows, orient="index")


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_json", nargs="+")
    parser.add_argument("--early", type=int, default=50)
    args = parser.parse_args(argv)
    print(convergence_table(args.run_json, args.early).to_markdown(floatfmt=".4g"))


if __name__ == "__main__":
    main()
