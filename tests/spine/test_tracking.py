"""What the MLflow store shows (issue 12): described experiments and runs, the classic-view tag,
a saved runs view with the RecErr columns, metrics at the table's scale, no empty "Default"
experiment, and artifacts that survive moving the results folder — read back through MLflow's
client and through the UI server's own artifact endpoints."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from meshae.run.config import compose_config, run_dir_of
from meshae.run.steps import evaluate_step, experiment_description, prepare_step, scaled_suffix, table_step, train_step
from meshae.run.tracking import (CLASSIC_KIND, KIND_TAG, NOTE_TAG, VIEW_KEY, VIEW_TAG, default_tracking_uri,
                                 make_relocatable, open_client, view_column)

PCA_ONLY = ["table.models=[pca]"]


def _cfg(results: Path, *overrides: str):
    return compose_config(["experiment=smoke", "train.device=cpu", "model=pca", f"paths.results={results}", *PCA_ONLY,
                           *overrides])


def test_metric_suffix_and_description_name_the_table_scale():
    assert scaled_suffix(100) == "_x100" and scaled_suffix(1.0) == "" and scaled_suffix(0.5) == "_x0.5"
    text = experiment_description(compose_config(["experiment=syn"]))
    assert "Table 8.5" in text and "SYN reconstruction error (x100)" in text and "`rec_err_mean_x100/<column>`" in text
    assert "_x" not in experiment_description(compose_config(["experiment=beams"])).split("Metrics:")[1].split(";")[0]


# The UI server's handlers, without meshae (whose resolver of proxied artifacts must not help):
# list and fetch an artifact as the run page does.
_UI_SERVER = textwrap.dedent(
    """
    import json, os, sys
    results, run_id = sys.argv[1], sys.argv[2]
    os.environ["_MLFLOW_SERVER_FILE_STORE"] = f"sqlite:///{results}/mlflow.db"
    os.environ["_MLFLOW_SERVER_ARTIFACT_DESTINATION"] = f"{results}/mlartifacts"
    os.environ["_MLFLOW_SERVER_SERVE_ARTIFACTS"] = "true"
    from mlflow.server import app
    client = app.test_client()
    listed = client.get(f"/ajax-api/2.0/mlflow/artifacts/list?run_uuid={run_id}&path=figures")
    image = client.get(f"/get-artifact?path=figures/loss_curve.png&run_uuid={run_id}")
    print(json.dumps({"status": [listed.status_code, image.status_code],
                      "files": sorted(f["path"] for f in listed.get_json().get("files", [])),
                      "png": image.data[:4] == b"\\x89PNG"}))
    assert "meshae" not in sys.modules
    """
)


@pytest.mark.slow
def test_tiny_run_is_described_scaled_and_relocatable(tmp_path):
    results = tmp_path / "results"
    cfg = _cfg(results)
    prepare_step(cfg)
    train_step(cfg)
    evaluate_step(cfg)
    table_step(cfg, overrides=PCA_ONLY)
    config_text = (Path(run_dir_of(cfg)) / "config.yaml").read_text()

    client = open_client(default_tracking_uri(results))
    assert [e.name for e in client.search_experiments()] == ["smoke"]  # "Default" is gone
    experiment = client.get_experiment_by_name("smoke")
    assert experiment.artifact_location == "mlflow-artifacts:/smoke"
    assert experiment.tags[KIND_TAG] == CLASSIC_KIND
    note = experiment.tags[NOTE_TAG]
    assert note.startswith("**Smoke test: tiny SYN** — reproduces Table 8.5")
    assert f"viewStateShareKey={VIEW_KEY}&workflowType=machine_learning" in note and "| PCA" in note  # link, table
    view = json.loads(experiment.tags[VIEW_TAG + VIEW_KEY])
    state = json.loads(view["state"])
    column = view_column("metrics", "rec_err_mean_x100/syn_tiny")
    assert view["name"] == "RecErr" and column in state["selectedColumns"] and state["orderByKey"] == column

    (run,) = client.search_runs([experiment.experiment_id])
    metrics = run.data.metrics
    assert metrics["rec_err_mean_x100/syn_tiny"] == pytest.approx(100 * metrics["rec_err_mean/syn_tiny"])
    assert metrics["rec_err_mean_x100"] == pytest.approx(100 * metrics["rec_err_mean"])
    assert run.data.tags[NOTE_TAG].startswith("**PCA on syn_tiny, seed 0**")
    assert "- `smoke`: RecErr x100 syn_tiny" in run.data.tags[NOTE_TAG]
    assert run.info.artifact_uri == f"mlflow-artifacts:/smoke/{run.info.run_id}/artifacts"
    run_id = run.info.run_id

    moved = tmp_path / "copied" / "results"
    moved.parent.mkdir()
    shutil.move(str(results), str(moved))
    assert not results.exists()
    from mlflow.tracking._tracking_service import utils as tracking_utils

    tracking_utils._artifact_repos_cache.clear()  # MLflow caches each run's repository (the old folder) per process
    client = open_client(default_tracking_uri(moved))  # Python, no server: resolved beside mlflow.db
    figures = {a.path for a in client.list_artifacts(run_id, "figures")}
    assert figures == {"figures/loss_curve.png", "figures/error_map_syn.png"}
    downloaded = client.download_artifacts(run_id, "config.yaml", str(tmp_path))
    assert Path(downloaded).read_text() == config_text

    env = {**os.environ, "PYTHONPATH": ""}
    served = subprocess.run([sys.executable, "-c", _UI_SERVER, str(moved), run_id], capture_output=True, text=True,
                            timeout=300, cwd=tmp_path, env=env)
    assert served.returncode == 0, served.stderr[-3000:]
    answer = json.loads(served.stdout.strip().splitlines()[-1])
    assert answer == {"status": [200, 200], "files": sorted(figures), "png": True}


def test_old_absolute_locations_become_relative(tmp_path):
    from mlflow.tracking import MlflowClient

    store = tmp_path / "results"
    store.mkdir()
    uri = default_tracking_uri(store)
    plain = MlflowClient(tracking_uri=uri)  # as the code before issue 12 made them
    inside = plain.create_experiment("old", artifact_location=(store / "mlartifacts" / "old").resolve().as_uri())
    outside = plain.create_experiment("elsewhere", artifact_location=(tmp_path / "elsewhere").resolve().as_uri())
    run = plain.create_run(inside)
    artifact = tmp_path / "note.txt"
    artifact.write_text("kept")
    plain.log_artifact(run.info.run_id, str(artifact))

    assert make_relocatable(uri) == 2  # the experiment and its run
    assert make_relocatable(uri) == 0
    client = open_client(uri)
    assert client.get_experiment(inside).artifact_location == "mlflow-artifacts:/old"
    assert client.get_experiment(outside).artifact_location == (tmp_path / "elsewhere").resolve().as_uri()
    assert client.get_run(run.info.run_id).info.artifact_uri == f"mlflow-artifacts:/old/{run.info.run_id}/artifacts"
    assert [a.path for a in client.list_artifacts(run.info.run_id)] == ["note.txt"]
    assert client.get_experiment("0").lifecycle_stage == "deleted"
