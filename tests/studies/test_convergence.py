"""Table 8.10's columns (meshae.studies.convergence): seconds per epoch and the loss after 50
epochs relative to the last, from a run's run.json."""

from __future__ import annotations

import json

import pytest

from meshae.studies.convergence import ModelHistory, convergence_row, convergence_summary, convergence_table, run_history


def test_convergence_row_is_the_percentage_by_which_epoch_50_exceeds_the_last():
    losses = [1.0 / epoch for epoch in range(1, 151)]  # loss 1/epoch: epoch 50 is 3x epoch 150
    row = convergence_row(losses, seconds_per_epoch=2.0)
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
    assert run_history(joint) == {"joint": ModelHistory([4.0, 2.0, 1.0], 4.0)}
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


def _run_json(path, losses, epoch_seconds=None, train_seconds=100.0):
    path.parent.mkdir(parents=True, exist_ok=True)
    info = {"train_seconds": train_seconds, "train_loss_history": {"joint": losses}}
    if epoch_seconds is not None:
        info["epoch_seconds_history"] = {"joint": epoch_seconds}
    path.write_text(json.dumps(info))
    return path


def test_epoch_times_beat_the_total_seconds_of_a_resumed_run(tmp_path):
    """A resumed run's train_seconds covers the epochs after the resume only; the per-epoch times
    the loop records since then cover all of them."""
    path = _run_json(tmp_path / "m" / "seed0-a" / "run.json", [3.0, 2.0, 1.0, 1.0], [5.0, 7.0, 6.0, 6.0], 12.0)
    assert run_history(path)["joint"].seconds_per_epoch == pytest.approx(6.0)
    partial = _run_json(tmp_path / "m" / "seed1-a" / "run.json", [3.0, 2.0], [None, 7.0], 12.0)  # older checkpoint
    assert run_history(partial)["joint"].seconds_per_epoch == pytest.approx(6.0)  # falls back to 12 s / 2


def test_table_8_10_summary_is_mean_and_std_over_seeds_beside_the_thesis(tmp_path):
    losses_a = [2.0] * 49 + [1.5] + [1.0] * 100  # epoch 50 is 50 % above the last
    losses_b = [2.0] * 49 + [2.0] + [1.0] * 100  # 100 %
    runs = {"cosma_spectral": [_run_json(tmp_path / "cosma_spectral" / f"seed{k}-a" / "run.json", losses, [t] * 150)
                               for k, (losses, t) in enumerate(((losses_a, 10.0), (losses_b, 20.0)))],
            "pca_like": [_run_json(tmp_path / "pca_like" / "seed0-b" / "run.json", [1.0] * 10, [1.0] * 10)]}
    table = convergence_summary(runs)
    spectral = table.loc["Spectral CoSMA"]
    assert spectral["runs"] == "2" and spectral["epochs"] == "150"
    assert spectral["seconds per epoch"] == "15 ± 5" and spectral["thesis (A100)"] == "14.1"
    assert spectral["loss after 50 epochs vs last, %"] == "75 ± 25" and spectral["thesis (50 vs 150), %"] == "6"
    short = table.loc["pca_like"]  # too short for the 50-epoch column, no thesis row
    assert short["loss after 50 epochs vs last, %"] == "–" and short["thesis (A100)"] == "–"
