"""Tiny end-to-end prepare -> train -> evaluate -> table in a temp dir (CPU, 2 epochs),
with the MLflow run's params, metrics and artifacts checked; two concurrent training
processes logging to one fresh SQLite store both land."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas as pd
import pytest

from meshae.run.config import ConfigError, compose_config, config_hash, run_dir_of
from meshae.run.steps import (convergence_table_step, evaluate_step, prepare_step, summary_paths, table_step,
                              train_step)

TINY = ["experiment=smoke", "train.device=cpu"]


def _cfg(results: Path, *overrides: str):
    return compose_config([*TINY, f"paths.results={results}", *overrides])


@pytest.mark.slow
def test_tiny_end_to_end_and_mlflow_contents(tmp_path):
    from mlflow.tracking import MlflowClient

    prepare_step(_cfg(tmp_path))
    index = json.loads((tmp_path / "prepare/syn_tiny/index.json").read_text())
    assert index["sequences"] == ["syn"] and index["info"]["params"]["n_grid"] == 6  # syn_tiny
    for model in ("pca", "fc_ae"):
        cfg = _cfg(tmp_path, f"model={model}")
        run_json = train_step(cfg)
        evaluate_step(cfg)
        run_dir = Path(run_dir_of(cfg))
        assert run_dir == tmp_path / f"train/syn_tiny/{model}/seed0-{config_hash(cfg)}"
        assert run_json == run_dir / "run.json" and (run_dir / "model.pt").exists()
        assert not (run_dir / "resume").exists()  # resume checkpoints are removed once done
    summary = json.loads((tmp_path / "evaluate/smoke/syn_tiny/pca/seed0/summary.json").read_text())
    per_shape = pd.read_csv(tmp_path / "evaluate/smoke/syn_tiny/pca/seed0/per_shape.csv")
    assert summary["groups"]["syn_tiny"]["n_shapes"] == len(per_shape) == 9  # 25% of 36 shapes
    assert summary["groups"]["syn_tiny"]["mean"] == pytest.approx(per_shape["rec_err"].mean())
    fc = json.loads((tmp_path / "evaluate/smoke/syn_tiny/fc_ae/seed0/summary.json").read_text())
    assert fc["groups"]["syn_tiny"]["mean"] > 0

    table = table_step(_cfg(tmp_path))
    text = table.read_text()
    assert table == tmp_path / "tables/smoke.md" and "| PCA" in text and "| FC-AE" in text
    csv = pd.read_csv(tmp_path / "tables/smoke.csv", index_col=0)
    assert float(csv.loc["FC-AE", "syn_tiny"]) == pytest.approx(fc["groups"]["syn_tiny"]["mean"] * 100, rel=1e-2)

    # Table 8.10's columns from the same run: the loop records each epoch's seconds in run.json
    fc_run = Path(run_dir_of(_cfg(tmp_path, "model=fc_ae"))) / "run.json"
    fc_info = json.loads(fc_run.read_text())
    (epoch_seconds,) = fc_info["epoch_seconds_history"].values()
    assert len(epoch_seconds) == 2 and all(seconds > 0 for seconds in epoch_seconds)
    assert fc_info["epoch_seconds_total"] == pytest.approx(sum(epoch_seconds))
    convergence = convergence_table_step(_cfg(tmp_path, "table.name=smoke_convergence"), runs={"fc_ae": [fc_run]})
    row = pd.read_csv(tmp_path / "tables/smoke_convergence.csv", index_col=0).loc["FC-AE"]
    assert convergence.exists() and row["epochs"] == 2 and float(row["seconds per epoch"]) == pytest.approx(
        sum(epoch_seconds) / 2, rel=1e-2)
    with pytest.raises(ConfigError, match="not in table.models"):
        convergence_table_step(_cfg(tmp_path), runs={"cosma_spectral": [fc_run]})

    client = MlflowClient(tracking_uri=f"sqlite:///{tmp_path / 'mlflow.db'}")
    experiment = client.get_experiment_by_name("smoke")
    runs = client.search_runs([experiment.experiment_id])
    assert sorted(r.info.run_name for r in runs) == ["fc_ae-syn_tiny-seed0", "pca-syn_tiny-seed0"]
    fc_run = next(r for r in runs if r.info.run_name == "fc_ae-syn_tiny-seed0")
    assert fc_run.data.params["train.epochs"] == "2" and fc_run.data.params["model.hidden"] == "[128]"
    assert fc_run.data.params["dataset.params.n_grid"] == "6"
    history = client.get_metric_history(fc_run.info.run_id, "train_loss/syn")
    assert [m.step for m in history] == [1, 2]
    assert fc_run.data.metrics["rec_err_mean/syn_tiny"] == pytest.approx(fc["groups"]["syn_tiny"]["mean"])
    artifacts = {a.path for a in client.list_artifacts(fc_run.info.run_id)}
    assert {"model.pt", "config.yaml", "evaluation"} <= artifacts
    assert {a.path for a in client.list_artifacts(fc_run.info.run_id, "evaluation")} == {
        "evaluation/per_shape.csv", "evaluation/embeddings.npz", "evaluation/summary.json"}


_WORKER = textwrap.dedent(
    """
    import sys, time
    from pathlib import Path
    import mlflow.tracking, torch  # import first, so that both processes hit the fresh store together
    from meshae.run.config import compose_config
    from meshae.run.steps import train_step
    results, seed = Path(sys.argv[1]), sys.argv[2]
    cfg = compose_config(["experiment=smoke", "model=fc_ae", "train.device=cpu", f"train.seed={seed}",
                          f"paths.results={results}", "train.epochs=3"])
    (results / f"ready-{seed}").touch()
    while not (results / "go").exists():
        time.sleep(0.01)
    train_step(cfg)
    """
)


def test_retry_survives_database_is_locked_and_reraises_other_errors():
    import sqlite3

    from meshae.run.tracking import with_retry

    calls = {"n": 0}

    def flaky():
        calls["n"] += 1
        if calls["n"] < 3:
            raise sqlite3.OperationalError("database is locked")
        return "ok"

    assert with_retry(flaky, "test", base_delay=0.001) == "ok" and calls["n"] == 3
    with pytest.raises(KeyError):
        with_retry(lambda: {}["missing"], "test", base_delay=0.001)
    with pytest.raises(sqlite3.OperationalError):
        with_retry(lambda: (_ for _ in ()).throw(sqlite3.OperationalError("database is locked")), "test",
                   attempts=2, base_delay=0.001)


@pytest.mark.slow
def test_two_concurrent_trainings_both_land_in_one_fresh_sqlite_store(tmp_path):
    from mlflow.tracking import MlflowClient

    prepare_step(_cfg(tmp_path))
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    workers = [subprocess.Popen([sys.executable, "-c", _WORKER, str(tmp_path), str(seed)], env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True) for seed in (0, 1)]
    deadline = time.monotonic() + 240
    while not all((tmp_path / f"ready-{seed}").exists() for seed in (0, 1)):
        assert time.monotonic() < deadline and all(w.poll() is None for w in workers), "workers did not start"
        time.sleep(0.05)
    (tmp_path / "go").touch()
    outputs = [worker.communicate(timeout=300)[0] for worker in workers]
    for worker, output in zip(workers, outputs):
        assert worker.returncode == 0, output[-3000:]
    client = MlflowClient(tracking_uri=f"sqlite:///{tmp_path / 'mlflow.db'}")
    experiments = [e for e in client.search_experiments() if e.name == "smoke"]
    assert len(experiments) == 1  # created once despite the race
    runs = client.search_runs([experiments[0].experiment_id])
    assert sorted(r.info.run_name for r in runs) == ["fc_ae-syn_tiny-seed0", "fc_ae-syn_tiny-seed1"]
    for run in runs:
        assert run.info.status == "FINISHED"
        assert len(client.get_metric_history(run.info.run_id, "train_loss/syn")) == 3
        assert run.data.params["train.seed"] in ("0", "1")


def test_a_snakemake_job_runs_its_stage_with_blas_limited_to_its_threads(tmp_path, monkeypatch):
    from types import SimpleNamespace

    from threadpoolctl import threadpool_info

    from meshae.run import snakemake_job, steps

    seen = []
    monkeypatch.setattr(steps, "prepare_step", lambda cfg: seen.append(
        [pool["num_threads"] for pool in threadpool_info() if pool["user_api"] == "blas"]))
    before = [pool["num_threads"] for pool in threadpool_info() if pool["user_api"] == "blas"]
    job = SimpleNamespace(log=[str(tmp_path / "prepare.log")], wildcards={"dataset": "syn_tiny"}, threads=1,
                          config={"results": str(tmp_path)}, params={}, input=[], output=[])
    snakemake_job.run_job(job, "prepare")
    assert seen and seen[0] and set(seen[0]) == {1}
    assert [pool["num_threads"] for pool in threadpool_info() if pool["user_api"] == "blas"] == before


def test_a_shared_run_keeps_the_table_it_was_trained_under(tmp_path):
    """A new table that shares a finished run (and sorts first) must not change the train job's
    params: the recorded table wins while it still plans the run; else the planned one."""
    import json

    from meshae.run.snakemake_job import recorded_table, train_table

    run_json = tmp_path / "run.json"
    assert recorded_table(run_json) is None and train_table("table_a", ["table_a", "table_b"], run_json) == "table_a"
    run_json.write_text(json.dumps({"experiment": "table_b"}))  # a run written before "table" was recorded
    assert train_table("table_a", ["table_a", "table_b"], run_json) == "table_b"
    run_json.write_text(json.dumps({"experiment": "my_mlflow_name", "table": "table_b"}))
    assert train_table("table_a", ["table_a", "table_b"], run_json) == "table_b"
    assert train_table("table_a", ["table_a"], run_json) == "table_a"  # table_b no longer plans it
    run_json.write_text("{not json")
    assert train_table("table_a", ["table_a", "table_b"], run_json) == "table_a"


def test_a_new_shared_run_trains_under_the_table_that_asks_for_the_densest_test_curve():
    """train.test_every stays out of a run's hash, so of the tables sharing a new run the one that
    asks for a test curve must name the train job, or its curve is silently dropped."""
    from meshae.run.snakemake_job import densest_curve_table

    assert densest_curve_table({"table_8_8": 0, "table_8_8_horse_thesis_setting": 10}) == "table_8_8_horse_thesis_setting"
    assert densest_curve_table({"a": 10, "b": 0, "c": 6, "d": 6}) == "c"
    assert densest_curve_table({"a": 0, "b": 0}) == "a"
    with pytest.raises(ValueError, match="no table"):
        densest_curve_table({})


def test_a_run_spec_carries_its_tables_test_every():
    from meshae.run.config import run_plan

    default, deformed = run_plan("table_8_8_horse_thesis_setting")
    assert (default.model, deformed.model) == ("cclb_ae_unsupervised", "cclb_ae_unsupervised_deformed_maps")
    (shared,) = [s for s in run_plan("table_8_8") if (s.dataset, s.model, s.seed) == (default.dataset, default.model, default.seed)]
    assert default.run_key == shared.run_key and (default.test_every, shared.test_every) == (10, 0)
    assert deformed.test_every == 10 and deformed.run_key != default.run_key


def test_an_evaluation_with_another_config_refuses_to_overwrite_the_tables_summary(tmp_path):
    """paths.eval_dir names table, dataset, model and seed, not the config: a hand-run evaluation
    with an override must not replace the table's summary (it did once, silently)."""
    table_cfg = _cfg(tmp_path, "model=pca", "tracking=none")
    prepare_step(table_cfg)
    train_step(table_cfg)
    summary = evaluate_step(table_cfg)
    first = json.loads(summary.read_text())
    assert evaluate_step(table_cfg) == summary  # the same config may evaluate again
    override = _cfg(tmp_path, "model=pca", "tracking=none", "model.latent_dim=3")
    assert config_hash(override) != config_hash(table_cfg)
    train_step(override)
    with pytest.raises(ValueError, match=f"holds the evaluation of config {first['config_hash']}.*delete it"):
        evaluate_step(override)
    assert json.loads(summary.read_text()) == first
    elsewhere = evaluate_step(_cfg(tmp_path, "model=pca", "tracking=none", "model.latent_dim=3",
                                   f"paths.eval_dir={tmp_path / 'by_hand'}"))
    assert json.loads(elsewhere.read_text())["config_hash"] == config_hash(override)


def test_a_partial_table_shows_the_runs_evaluated_so_far_and_names_the_missing_ones(tmp_path):
    cfg = _cfg(tmp_path, "model=pca", "tracking=none")
    prepare_step(cfg)
    train_step(cfg)
    evaluate_step(cfg)
    with pytest.raises(FileNotFoundError, match="evaluations missing.*table.partial=true"):
        table_step(_cfg(tmp_path, "tracking=none"))
    table = table_step(_cfg(tmp_path, "tracking=none", "table.partial=true"))
    assert table == tmp_path / "tables/smoke_partial.md" and not (tmp_path / "tables/smoke.md").exists()
    text = table.read_text()
    planned = len(summary_paths(_cfg(tmp_path)))
    assert text.startswith(f"# PARTIAL (1 of {planned} runs)")
    assert f"not evaluated yet ({planned - 1}): " in text and "/fc_ae/seed0/summary.json" in text
    csv = pd.read_csv(tmp_path / "tables/smoke_partial.csv", index_col=0)
    assert csv.loc["PCA", "seeds"] == 1 and csv.loc["FC-AE", "seeds"] == 0
