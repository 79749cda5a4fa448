"""Time-series prediction (§9.2): predictors on known systems, the delay embedding, the study's
plumbing with an identity model, and a small end-to-end run on BEAMS with the PCA."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import torch

from meshae import dynamics
from meshae.datasets.contract import MeshSequence
from meshae.models.base import MeshAutoencoder
from meshae.studies import timeseries as ts
from meshae.studies.reconstruction import CollectionMember
from meshae.training.bundle import TrainedModels


def _linear_system(n_series=6, n_steps=25, seed=0):
    """x_{t+1} = A x_t with a known A (a damped rotation and a decay): series (M, T, 3)."""
    angle, radius = 0.3, 0.97
    a = np.array([[radius * np.cos(angle), -radius * np.sin(angle), 0.0],
                  [radius * np.sin(angle), radius * np.cos(angle), 0.0],
                  [0.0, 0.0, 0.8]])
    rng = np.random.default_rng(seed)
    states = [rng.normal(size=(n_series, 3))]
    for _ in range(n_steps - 1):
        states.append(states[-1] @ a.T)
    return a, np.stack(states, axis=1)


def test_dmd_recovers_the_eigenvalues_and_predicts_a_linear_system_exactly():
    a, series = _linear_system()
    dmd = dynamics.ExactDMD(rank=3).fit(series[:4])
    expected = np.sort_complex(np.linalg.eigvals(a))
    np.testing.assert_allclose(np.sort_complex(dmd.eigenvalues), expected, atol=1e-10)
    reference = dynamics.ExactDMD.pydmd(*dynamics._one_step_pairs(series[:4]), rank=3)
    np.testing.assert_allclose(np.sort_complex(reference.eigs), expected, atol=1e-8)
    predicted = dmd.predict(series[4:, :10], 15)
    np.testing.assert_allclose(predicted, series[4:, 10:], atol=1e-10)


def test_delay_dmd_predicts_a_scalar_second_order_recurrence_exactly():
    # y_{t+1} = 1.6 y_t - 0.8 y_{t-1}: not first order in y, linear in (y_t, y_{t-1}) (d = 2, tau = 1)
    rng = np.random.default_rng(1)
    y = np.zeros((5, 30, 1))
    y[:, :2, 0] = rng.normal(size=(5, 2))
    for t in range(2, 30):
        y[:, t] = 1.6 * y[:, t - 1] - 0.8 * y[:, t - 2]
    delay = dynamics.DelayDMD(rank=2, tau=1, d=2).fit(y[:3])
    np.testing.assert_allclose(delay.predict(y[3:, :8], 22), y[3:, 8:], atol=1e-9)
    plain = dynamics.ExactDMD(rank=1).fit(y[:3])
    assert np.abs(plain.predict(y[3:, :8], 22) - y[3:, 8:]).max() > 1e-2  # the plain DMD cannot


def test_delay_embedding_shape_and_ordering():
    series = np.arange(2 * 10 * 3, dtype=float).reshape(2, 10, 3)
    embedded = dynamics.delay_embedding(series, tau=2, d=3)
    assert embedded.shape == (2, 10 - 4, 9)
    # row j is time t = j + (d-1) tau = j + 4; blocks A_t, A_{t-2}, A_{t-4}
    np.testing.assert_array_equal(embedded[1, 0], np.concatenate([series[1, 4], series[1, 2], series[1, 0]]))
    np.testing.assert_array_equal(embedded[0, -1], np.concatenate([series[0, 9], series[0, 7], series[0, 5]]))
    with pytest.raises(ValueError, match="needs 5 steps"):
        dynamics.delay_embedding(series[:, :4], tau=2, d=3)


def test_knn_on_a_training_series_returns_its_continuation():
    rng = np.random.default_rng(2)
    train = np.cumsum(rng.normal(size=(8, 20, 4)), axis=1)
    knn = dynamics.NearestNeighbours(k=1).fit(train)
    np.testing.assert_array_equal(knn.predict(train[[5, 2], :7], 13), train[[5, 2], 7:])
    three = dynamics.NearestNeighbours(k=3).fit(train).predict(train[[5], :7], 13)
    distances = ((train[:, :7] - train[5, :7]) ** 2).sum((1, 2))
    np.testing.assert_allclose(three[0], train[np.argsort(distances)[:3], 7:].mean(0))


def test_delay_nn_learns_a_linear_system_well():
    _, series = _linear_system(n_series=30, n_steps=25)
    nn = dynamics.DelayNN(hidden=32, tau=1, d=1, epochs=400, lr=1e-2, seed=0).fit(series[:24])
    error = np.abs(nn.predict(series[24:, :10], 5) - series[24:, 10:15]).max()
    assert nn.history[-1] < 0.05 * nn.history[0]
    assert error < 0.1 * np.abs(series[24:, 10:15]).max()


class IdentityModel(MeshAutoencoder):
    """A joint model whose features are the vertices themselves (one unit per vertex)."""

    input_kind = "irregular"
    per_connectivity = False

    def __init__(self):
        super().__init__(latent_dim=3)

    def encode(self, inputs, key=None):
        return inputs.reshape(inputs.shape[0], -1)

    def decode(self, latent, key=None):
        return latent.reshape(latent.shape[0], -1, 3)

    def pack_features(self, latent, state, key=None):
        return latent.reshape(latent.shape[0], -1, 3)


def _linear_collection(n_sims=6, n_steps=12):
    """Two components (3 and 5 vertices) whose vertices follow one linear system; simulation 0
    to 3 train, 4 and 5 are test."""
    a, _ = _linear_system()
    rng = np.random.default_rng(3)
    members = []
    for name, n_vertices in (("part_a", 3), ("part_b", 5)):
        start = rng.normal(size=(n_sims, n_vertices, 3))
        frames = [start]
        for _ in range(n_steps - 1):
            frames.append(frames[-1] @ a.T)
        vertices = np.stack(frames, axis=1).reshape(n_sims * n_steps, n_vertices, 3)
        simulation = np.repeat(np.arange(n_sims), n_steps)
        timestep = np.tile(np.arange(n_steps), n_sims)
        split = np.where(simulation < 4, "train", "test").tolist()
        faces = np.array([[0, 1, 2]] + ([[1, 3, 2], [2, 3, 4]] if n_vertices == 5 else []), dtype=np.int32)
        sequence = MeshSequence(name, faces, vertices, split,
                                attributes={"simulation": simulation.tolist(), "timestep": timestep.tolist()})
        members.append(CollectionMember(sequence))
    return members


def test_identity_model_decodes_predictions_to_the_predicted_features():
    members = _linear_collection()
    models = TrainedModels(joint=IdentityModel())
    series = ts.encode_series(models, members, n_steps=12, device="cpu")
    assert series.states["part_b"].shape == (6, 12, 5, 3)
    train, test = ts.split_simulations(members[0])
    assert (train, test) == ([0, 1, 2, 3], [4, 5])
    settings = ts.TimeseriesSettings(n_steps=12, inputs=(5,))
    # shifted to start at zero (§9.2.2) the linear system becomes affine, y' = A y + (A - I) x_0,
    # which a delay embedding with d = 2 makes linear again: (y_{t+1} - y_t) = A (y_t - y_{t-1})
    predicted = ts.predict_states(series, train, test, "dmd_delay", {"rank": 6, "tau": 1, "d": 2}, 5, settings)
    truth = series.states["part_b"][4:, 5:]
    np.testing.assert_allclose(predicted["part_b"], truth, atol=1e-5)  # float32 frames
    plain = ts.predict_states(series, train, test, "dmd", {"rank": 3}, 5, settings)
    assert np.abs(plain["part_b"] - truth).max() > 1e-3
    scored = ts.score_predictions(models, members, series, predicted, test, 5, device="cpu")
    assert len(scored) == 2 * 2 * 7
    np.testing.assert_allclose(scored["err_true"], 0.0, atol=1e-9)
    # the decoded prediction equals the predicted features (identity decoder), also when they are off
    shifted = {name: values + 0.1 for name, values in predicted.items()}
    scored = ts.score_predictions(models, members, series, shifted, test, 5, device="cpu")
    expected = {"part_a": 3 * 3 * 0.01, "part_b": 5 * 3 * 0.01}
    np.testing.assert_allclose(scored["err_true"], scored["component"].map(expected), rtol=1e-5)
    np.testing.assert_allclose(scored["err_rec"], scored["err_true"], rtol=1e-5)


def test_parameter_search_uses_training_simulations_only():
    members = _linear_collection(n_sims=8)
    models = TrainedModels(joint=IdentityModel())
    series = ts.encode_series(models, members, n_steps=12, device="cpu")
    series.states = {name: values.copy() for name, values in series.states.items()}
    for values in series.states.values():
        values[4:] = np.nan  # the search must never look at simulations 4 and up
    settings = ts.TimeseriesSettings(n_steps=12, rank=(1, 6), tau=(1, 2), d=(1, 2))
    params, scores = ts.choose_parameters(series, [0, 1, 2, 3], "dmd_delay", 6, settings)
    assert np.isfinite(scores["score"]).all() and (params["rank"], params["d"]) == (6, 2)
    assert scores["score"].min() < 1e-9


def test_run_study_rows_and_summary():
    members = _linear_collection()
    models = TrainedModels(joint=IdentityModel())
    settings = ts.TimeseriesSettings(n_steps=12, inputs=(5, 6), k=1, rank=(6,), tau=(1,), d=(1, 2), hidden=(8,),
                                     nn_epochs=20, nn_seeds=(0, 1), validation_fraction=0.25)
    per_step, chosen = ts.run_study(models, members, settings, device="cpu")
    summary = ts.summarize_predictions(per_step)
    methods = set(zip(summary["scope"], summary["method"]))
    assert methods == {("-", "model"), ("joint", "knn"), ("joint", "dmd"), ("joint", "dmd_delay"),
                       ("separate", "dmd_delay"), ("joint", "nn_delay")}
    nn = summary[summary["method"] == "nn_delay"]
    assert (nn["n_seeds"] == 2).all()
    exact = summary[summary["method"].isin(["model", "dmd_delay"])]
    assert (exact["err_true"] < 1e-9).all()
    assert set(chosen["components"]) == {"all", "part_a", "part_b"}
