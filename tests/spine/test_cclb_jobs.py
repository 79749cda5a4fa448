"""The CCLB-AE's collection-context stages (meshae.run.cclb_jobs) and a tiny CCLB-AE through
prepare -> operators -> maps -> basis -> train -> evaluate, with the joint-embedding figure."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from meshae.run.cclb_jobs import basis_step, context_dir, context_hash, maps_step, operators_step
from meshae.run.config import compose_config
from meshae.run.steps import evaluate_step, prepare_step, train_step

TINY_CCLB = ["experiment=smoke", "train.device=cpu", "tracking.enabled=false", "model=cclb_ae_syn",
             "model.width=8", "model.n_blocks=1", "model.mlp_hidden=[8]", "model.k_eig=16",
             "model.train.epochs=2", "model.train.batch_size=4"]


def _cfg(results: Path, *overrides: str):
    return compose_config([*TINY_CCLB, f"paths.results={results}", *overrides])


def test_context_hash_ignores_seed_and_optimizer_but_not_the_basis(tmp_path):
    base = context_hash(_cfg(tmp_path))
    assert context_hash(_cfg(tmp_path, "train.seed=3", "model.train.lr=0.01")) == base
    assert context_hash(_cfg(tmp_path, "model.k2=2", "model.latent_dim=6")) != base


@pytest.mark.slow
def test_cclb_stages_train_and_evaluate_on_syn_tiny(tmp_path):
    cfg = _cfg(tmp_path)
    prepare_step(cfg)
    operators = json.loads(operators_step(cfg).read_text())
    assert operators["sequences"]["syn"]["frames"] == 36 and operators["k_eig"] == 16
    maps = json.loads(maps_step(cfg).read_text())
    assert maps["templates"] == {}  # one connectivity: no maps between templates
    basis = json.loads(basis_step(cfg).read_text())
    assert basis["keys"] == ["syn"] and basis["k1"] == 8 and basis["k2"] == 3
    assert np.all(np.diff(basis["eigenvalues"]) >= 0) and basis["eigenvalues"][0] == pytest.approx(0, abs=1e-8)
    assert (context_dir(cfg) / "basis.json").exists()

    run = json.loads(train_step(cfg).read_text())
    assert run["parameters"] > 0 and np.isfinite(run["final_train_loss"]["joint"])
    summary = json.loads(evaluate_step(cfg).read_text())
    assert np.isfinite(summary["overall_mean"]) and summary["overall_mean"] > 0
    figures = tmp_path / "evaluate/smoke/syn_tiny/cclb_ae_syn/seed0/figures"
    assert (figures / "joint_embedding.png").stat().st_size > 10_000
    points = np.load(figures / "joint_embedding.npz")
    assert points["syn"].shape == (36, 2)


@pytest.mark.slow
def test_the_maps_stage_warms_both_directions_of_the_unsupervised_frame_maps(tmp_path):
    """With unsupervised maps, cclb_maps reports every frame's frame -> template error and warms the
    pooling's template -> frame maps of all 36 SYN frames (so training computes none)."""
    cfg = _cfg(tmp_path, "model.maps=unsupervised",
               "+model.frame_map_params={k_init: 4, k_final: 12, zoomout_samples: 200}")
    prepare_step(cfg)
    operators_step(cfg)
    maps = json.loads(maps_step(cfg).read_text())
    assert maps["pooling_maps"] == {"syn": 36}
    assert maps["frames"]["syn"]["frames"] == 36 and len(maps["frames"]["syn"]["per_frame"]) == 36
