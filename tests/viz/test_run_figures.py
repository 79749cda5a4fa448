"""The run layer's figures: train_step writes the loss curve, evaluate_step the error maps of the
median and the worst test shape per connectivity; both land in the run's directory and among
the MLflow run's artifacts, and a failing figure does not fail the step."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from meshae.run.config import compose_config, run_dir_of
from meshae.run.steps import evaluate_step, prepare_step, train_step


def _cfg(results: Path, *overrides: str):
    return compose_config(["experiment=smoke", "train.device=cpu", "model=pca", f"paths.results={results}", *overrides])


@pytest.mark.slow
def test_train_and_evaluate_write_and_log_figures(tmp_path, monkeypatch, caplog):
    from mlflow.tracking import MlflowClient

    cfg = _cfg(tmp_path)
    prepare_step(cfg)
    train_step(cfg)
    evaluate_step(cfg)
    loss_curve = Path(run_dir_of(cfg)) / "figures" / "loss_curve.png"
    eval_dir = tmp_path / "evaluate/smoke/syn_tiny/pca/seed0"
    error_map = eval_dir / "figures" / "error_map_syn.png"
    for png in (loss_curve, error_map):
        with Image.open(png) as image:
            assert image.format == "PNG" and image.width > 500
    assert not list(eval_dir.glob("figures/.*.tmp"))  # written atomically, no temporary left
    with Image.open(error_map) as image:
        pixels = np.asarray(image.convert("RGB")).astype(int)
    assert ((pixels.max(axis=2) - pixels.min(axis=2)) > 60).mean() > 0.01  # the error panels are coloured

    client = MlflowClient(tracking_uri=f"sqlite:///{tmp_path / 'mlflow.db'}")
    run = client.search_runs([client.get_experiment_by_name("smoke").experiment_id])[0]
    assert {a.path for a in client.list_artifacts(run.info.run_id, "figures")} == {
        "figures/loss_curve.png", "figures/error_map_syn.png"}

    # the figure shows the table's median and worst shapes, and its RecErr agrees with the table's
    per_shape = pd.read_csv(eval_dir / "per_shape.csv")
    import meshae.viz.figures as figures

    shown = {}
    original = figures.error_map_figure

    def spy(truths, reconstructions, faces, **kwargs):
        shown["rec_err"] = [float(((t - r) ** 2).sum()) for t, r in zip(truths, reconstructions)]
        shown["labels"] = kwargs["labels"]
        return original(truths, reconstructions, faces, **kwargs)

    monkeypatch.setattr(figures, "error_map_figure", spy)
    evaluate_step(cfg)
    ordered = np.sort(per_shape["rec_err"].to_numpy())
    assert shown["rec_err"] == pytest.approx([ordered[(len(ordered) - 1) // 2], ordered[-1]], rel=1e-4)
    assert shown["labels"][0].startswith("median: ") and shown["labels"][1].startswith("worst: ")

    # a figure that cannot be drawn is logged, and the evaluation still writes its results
    def broken(*args, **kwargs):
        raise RuntimeError("no figure today")

    monkeypatch.setattr(figures, "error_map_figure", broken)
    error_map.unlink()
    with caplog.at_level(logging.ERROR, logger="meshae.run.steps"):
        summary = evaluate_step(cfg)
    assert summary.exists() and not error_map.exists()
    assert "could not draw" in caplog.text and "no figure today" in caplog.text
