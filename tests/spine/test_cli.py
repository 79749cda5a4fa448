"""Console scripts: Hydra overrides on the command line, clear failures with exit code 1."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

BIN = Path(sys.executable).parent


def _run(script: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(BIN / script), *args], capture_output=True, text=True, timeout=120)


def test_console_scripts_report_config_errors_with_the_key_and_exit_1(tmp_path):
    wrong_type = _run("meshae-train", "train.epochs=abc", f"paths.results={tmp_path}")
    assert wrong_type.returncode == 1 and "full_key: train.epochs" in wrong_type.stderr + wrong_type.stdout
    unknown = _run("meshae-evaluate", "+model.widht=3", f"paths.results={tmp_path}", "tracking.enabled=false")
    assert unknown.returncode == 1 and "unknown keys ['model.widht']" in unknown.stderr + unknown.stdout
    assert not any(tmp_path.iterdir())  # nothing written


def test_prepare_then_diverging_training_then_print_composed_config(tmp_path):
    prepared = _run("meshae-prepare", "dataset=syn_tiny", f"paths.results={tmp_path}")
    assert prepared.returncode == 0, prepared.stderr
    assert (tmp_path / "prepare/syn_tiny/index.json").exists() and (tmp_path / "prepare/syn_tiny/syn.npz").exists()
    diverged = _run("meshae-train", "experiment=smoke", "model=fc_ae", "train.lr=1e12", "train.epochs=20",
                    f"paths.results={tmp_path}", "tracking.enabled=false")
    assert diverged.returncode == 1
    assert "FullyConnectedAutoencoder[syn]: loss became nan at epoch 1, batch 2" in diverged.stdout + diverged.stderr
    assert not list(tmp_path.glob("train/syn_tiny/fc_ae/*/model.pt"))
    shown = _run("meshae-train", "experiment=beams", "model=fc_ae", "--cfg", "job")
    assert shown.returncode == 0 and "hidden:\n  - 128" in shown.stdout and "name: beams" in shown.stdout
