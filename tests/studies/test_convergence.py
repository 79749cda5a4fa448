"""Table 8.10's columns (meshae.studies.convergence): seconds per epoch and the loss after 50
epochs relative to the last, from a run's run.json."""

from __future__ import annotations

import json

import pytest

from meshae.studies.convergence import convergence_row, convergence_table, run_history


def test_convergence_row_is_the_percentage_by_which_epoch_50_exceeds_the_last():
    losses = [1.0 / epoch for epoch in range(1, 151)]  # loss 1/epoch: epoch 50 is 3x epoch 150
    row = convergence_row(losses, seconds=300.0)
    assert row["epochs"] == 150 and row["seconds_per_epoch"] == pytest.approx(2.0)
    assert row["loss_50_vs_last_percent"] == pytest.approx(200.0)
    assert "loss_50_vs_last_percent" not in convergence_row(losses[:20], 10.0)  # too short to say
    with pytest.raises(ValueError, match="no training losses"):
        convergence_row([], 1.0)


def test_runs_of_a_joint_and_of_per_connectivity_models(tmp_path):
    joint = tmp_path / "cosma_spectral" / "seed0-abc" / "run.json"
    per = tmp_path / "coma" / "seed0-def" / "run.json"
    for path, history in ((joint, {"joint": [4.0, 2.0, 1.0]}), (per, {"horse": [2.0, 1.0], "camel": [6.0, 3.0]})):
        path.parent.mkdir(parents=True)
        path.write_text(json.dumps({"train_seconds": 12.0, "train_loss_history": history}))
    assert run_history(joint) == ({"joint": [4.0, 2.0, 1.0]}, 12.0)
    table = convergence_table([joint, per], early=2)
    assert list(table.index) == ["cosma_spectral/seed0-abc", "coma/seed0-def/horse", "coma/seed0-def/camel"]
    assert table.loc["cosma_spectral/seed0-abc", "seconds_per_epoch"] == pytest.approx(4.0)
    assert table.loc["coma/seed0-def/camel", "seconds_per_epoch"] == pytest.approx(3.0)  # 12 s over 2 models, 2 epochs
    assert table.loc["coma/seed0-def/horse", "loss_2_vs_last_percent"] == pytest.approx(0.0)


def test_a_broken_run_json_names_the_file(tmp_path):
    path = tmp_path / "run.json"
    path.write_text("{not json")
    with pytest.raises(ValueError, match="run.json: not a readable run.json"):
        run_history(path)
    path.write_text(json.dumps({"train_seconds": 1.0, "final_train_loss": {}}))
    with pytest.raises(ValueError, match="no per-epoch training loss"):
        run_history(path)
