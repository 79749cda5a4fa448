"""The time-series study through its run layer on a small BEAMS: prepare → train (PCA) →
features → predictions → Table 9.5 and Fig. 9.5, in a temp results folder."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from meshae.run.config import compose_config
from meshae.run.steps import prepare_step, train_step
from meshae.run.timeseries_jobs import features_path, features_step, figure_path, load_series, predict_step, table_step


def _cfg(tmp_path, *extra):
    return compose_config([
        "experiment=table_9_5", "model=pca", f"paths.results={tmp_path}", "tracking.enabled=false",
        "dataset.params.n_simulations=8", "dataset.params.n_test_simulations=4",
        "dataset.params.components=[rail_left,channel]",
        "timeseries.inputs=[10]", "timeseries.search.rank=[3,6]", "timeseries.search.tau=[1,2]",
        "timeseries.search.d=[2]", "timeseries.search.hidden=[8]", "timeseries.nn.epochs=20",
        "timeseries.nn.seeds=[0,1]", "timeseries.search.validation_fraction=0.25", *extra,
    ])


def test_table_9_5_pipeline_on_a_small_beams(tmp_path):
    cfg = _cfg(tmp_path)
    prepare_step(cfg)
    train_step(cfg)
    features_step(cfg)
    series = load_series(features_path(cfg), 29)
    assert series.simulations.tolist() == list(range(8))
    assert series.states["channel"].shape == (8, 29, 1, 10)  # PCA: one unit, hr = 10, no state
    with pytest.raises(ValueError, match="rebuild them"):
        load_series(features_path(cfg), 20)

    chosen_path = predict_step(cfg)
    payload = json.loads(chosen_path.read_text())
    per_step = pd.read_csv(chosen_path.parent / "per_step.csv")
    assert {c["scope"] for c in payload["chosen"]} == {"separate"}  # one space per component: no joint rows
    assert sorted(per_step["simulation"].unique()) != []
    test_sims = sorted(per_step["simulation"].unique())
    assert len(test_sims) == 4 and set(per_step["step"]) == set(range(10, 29))
    nn = per_step[per_step["method"] == "nn_delay"]
    assert sorted(nn["seed"].unique()) == [0, 1]
    model = per_step[per_step["method"] == "model"]
    assert (model["err_rec"] == 0).all() and (model["err_true"] > 0).all()
    summary = {(r["method"], r["scope"]): r for r in payload["summary"]}
    assert summary[("dmd_delay", "separate")]["err_true"] < summary[("knn", "separate")]["err_true"]

    table = table_step(cfg, [chosen_path])
    text = table.read_text()
    assert "DMD & delay embedding" in text and "0.54" in text  # the thesis's separate-components row, s = 10
    csv = pd.read_csv(table.with_suffix(".csv"))
    knn = csv[(csv["method"] == "kNN") & (csv["s"] == 10)].iloc[0]
    expected = per_step[per_step["method"] == "knn"]["err_true"].mean()
    assert knn["mean_true"] == pytest.approx(expected)
    assert np.isfinite(csv["mean_rec"]).all()
    png = figure_path(cfg, "beams_ts", "pca")
    assert png.exists() and png.stat().st_size > 10_000
