"""The authors' GALLOP SR frames as an SR collection of their own (conf/dataset/gallop_authors_sr.yaml):
patches recovered from the base meshes, identity maps, the elephant unseen (Table 8.6's control)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd

from meshae.remesh.collection import load_sr_collection
from meshae.run.config import compose_config
from meshae.run.steps import evaluate_step, prepare_sr_step, prepare_step, train_step


def test_patch_pca_on_the_authors_sr_frames_with_the_elephant_unseen(shared_data, tmp_path, monkeypatch):
    monkeypatch.setenv("MESHAE_SHARED_DATA", str(shared_data))
    cfg = compose_config(["experiment=table_8_6_authors_sr_reduced", "model=patch_pca", "train.device=cpu",
                          "tracking.enabled=false", f"paths.results={tmp_path}"])
    prepare_step(cfg)
    prepare_sr_step(cfg)
    collection = load_sr_collection(cfg.paths.prepared_sr)
    assert {name: item.hierarchy.patch_vertices.shape for name, item in collection.items()} == {
        "horse_sr4": (115, 153), "camel_sr4": (100, 153), "elephant_sr4": (120, 153)}
    run = json.loads(train_step(cfg).read_text())
    assert run["trained_on"] == ["horse_sr4", "camel_sr4"] and run["test_only"] == ["elephant_sr4"]
    per_shape = pd.read_csv(evaluate_step(cfg).with_name("per_shape.csv"))
    assert len(per_shape) == 3 * 14
    # no irregular mesh: RecErr (a sum over vertices, eq. (8.1)) is model_mse times the SR vertex count
    n_vertices = per_shape["sequence"].map({"horse_sr4": 14745, "camel_sr4": 12802, "elephant_sr4": 15362})
    assert np.allclose(per_shape["rec_err"], per_shape["model_mse"] * n_vertices, rtol=1e-4)
    # the unseen elephant is reconstructed, worse than the two animals the patch PCA saw
    by_animal = per_shape.groupby("sequence")["model_mse"].mean()
    assert by_animal["elephant_sr4"] > by_animal[["horse_sr4", "camel_sr4"]].max()
    assert by_animal.max() < 1e-3
