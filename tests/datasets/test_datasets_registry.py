"""The dataset registry: names, parameters, missing data, and prepare -> load_collection round trips."""

from __future__ import annotations

import json

import numpy as np
import pytest

from meshae.datasets import DATASETS, load_collection, load_dataset, prepare_dataset


def test_registered_names():
    assert set(DATASETS) == {"syn", "beams", "gallop", "gallop_sr", "faust", "scape", "folder"}
    with pytest.raises(ValueError, match="available: beams, faust, folder, gallop, gallop_sr, scape, syn"):
        load_dataset("truck")


def test_missing_real_data_says_where_and_how(tmp_path, monkeypatch):
    monkeypatch.setenv("MESHAE_SHARED_DATA", str(tmp_path))
    with pytest.raises(FileNotFoundError) as info:
        load_dataset("faust")
    message = str(info.value)
    assert str(tmp_path / "faust") in message and "data/raw/faust" in message and "MESHAE_SHARED_DATA" in message
    with pytest.raises(ValueError, match="needs root"):
        load_dataset("folder")


def test_prepare_syn_round_trip(tmp_path):
    out = prepare_dataset("syn", tmp_path / "syn", seed=3)
    index = json.loads((out / "index.json").read_text())
    assert index["info"] == {"dataset": "syn", "params": {"seed": 3}}
    (loaded,) = load_collection(out)
    (made,) = load_dataset("syn", seed=3)
    np.testing.assert_array_equal(loaded.vertices, made.vertices)
    np.testing.assert_array_equal(loaded.faces, made.faces)
    assert loaded.split == made.split and loaded.attributes["gamma"] == made.attributes["gamma"]


def test_prepare_beams_round_trip_with_list_params(tmp_path):
    params = {"n_simulations": 4, "n_timesteps": 5, "components": ["sill", "channel"]}
    out = prepare_dataset("beams", tmp_path / "beams", **params)
    loaded = load_collection(out)
    assert [s.name for s in loaded] == ["sill", "channel"]
    assert json.loads((out / "index.json").read_text())["info"]["params"] == params
    made = load_dataset("beams", **params)
    for a, b in zip(loaded, made):
        np.testing.assert_array_equal(a.vertices, b.vertices)
        assert a.attributes["pattern"] == b.attributes["pattern"] and a.info["test_simulations"] == b.info["test_simulations"]


@pytest.mark.shared_data
def test_gallop_default_root_uses_shared_data(shared_data, tmp_path):
    (horse,) = load_dataset("gallop", animals=["horse"])
    assert horse.vertices.shape == (48, 8431, 3) and str(shared_data) in horse.source
    out = prepare_dataset("gallop_sr", tmp_path / "sr", animals=["horse"], root=shared_data / "gallop")
    (sr,) = load_collection(out)
    assert sr.name == "horse_sr4" and sr.faces.shape == (29440, 3)
    assert json.loads((out / "index.json").read_text())["info"]["params"]["root"] == str(shared_data / "gallop")
