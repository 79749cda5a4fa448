"""PCA (§3.3) and FC-AE baselines, the model registry and the bundle round trip."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from meshae.models import FullyConnectedAutoencoder, PCAAutoencoder, build_model
from meshae.studies.reconstruction import fit_models, normalize_sequences, per_shape_errors, summarize
from meshae.training import TrainSettings
from meshae.training.bundle import load_model_bundle, save_model_bundle

from .helpers import low_rank_sequence


def test_pca_full_rank_reconstructs_training_frames_exactly():
    rng = np.random.default_rng(1)
    frames = torch.as_tensor(rng.normal(size=(12, 7, 3)))
    pca = PCAAutoencoder(n_vertices=7, latent_dim=12)  # hr = min(T, 3n) = 12
    pca.fit(frames)
    np.testing.assert_allclose(pca(frames).numpy(), frames.numpy(), atol=1e-10)
    # fewer components lose information on full-rank random data
    small = PCAAutoencoder(n_vertices=7, latent_dim=3)
    small.fit(frames)
    assert float(((small(frames) - frames) ** 2).sum()) > 1.0


def test_pca_components_are_orthonormal_and_errors_follow_eckart_young():
    rng = np.random.default_rng(2)
    data = torch.as_tensor(rng.normal(size=(20, 5, 3)))
    pca = PCAAutoencoder(5, 4)
    pca.fit(data)
    gram = pca.components @ pca.components.T
    np.testing.assert_allclose(gram.numpy(), np.eye(4), atol=1e-12)
    centred = (data.reshape(20, -1) - data.reshape(20, -1).mean(0)).numpy()
    singular = np.linalg.svd(centred, compute_uv=False)
    residual = float(((pca(data) - data) ** 2).sum())
    assert residual == pytest.approx(float((singular[4:] ** 2).sum()), rel=1e-9)


def test_pca_rec_err_on_low_rank_collection_is_zero_and_rank_deficient_hr_is_not():
    sequence = normalize_sequences([low_rank_sequence("grid", rank=3)])[0]
    models, _ = fit_models([sequence], lambda s: build_model("pca", s.n_vertices, 3), TrainSettings(progress=False))
    errors = per_shape_errors(models, [sequence], device="cpu")
    assert len(errors) == 6 and errors["rec_err"].max() < 1e-10
    too_small, _ = fit_models([sequence], lambda s: build_model("pca", s.n_vertices, 2), TrainSettings(progress=False))
    assert per_shape_errors(too_small, [sequence], device="cpu")["rec_err"].mean() > 1e-4


def test_pca_rejects_hr_above_rank_bound_with_clear_message():
    pca = PCAAutoencoder(n_vertices=4, latent_dim=10)
    with pytest.raises(ValueError, match=r"latent_dim \(hr\) = 10 exceeds the 6 components"):
        pca.fit(torch.zeros(6, 4, 3))
    with pytest.raises(RuntimeError, match="not fitted"):
        PCAAutoencoder(4, 2).encode(torch.zeros(1, 4, 3))


def test_fc_ae_shapes_standardization_and_input_check():
    model = FullyConnectedAutoencoder(n_vertices=6, latent_dim=2, hidden=[8, 4])
    train = torch.randn(10, 6, 3) * 3 + 5
    assert model.embed(train).shape == (10, 2)
    assert model(train).shape == (10, 6, 3)
    # §8.1: every mesh as a whole to zero mean and unit standard deviation, undone on the output
    standardized, (mean, std) = model.normalize(train)
    torch.testing.assert_close(standardized.mean(dim=1), torch.zeros(10, 3), atol=1e-5, rtol=0)
    torch.testing.assert_close(standardized.pow(2).mean(dim=(1, 2)), torch.ones(10), atol=1e-5, rtol=0)
    torch.testing.assert_close(model.denormalize(standardized, (mean, std)), train, atol=1e-5, rtol=1e-5)
    # a translated and scaled mesh is reconstructed translated and scaled alike
    moved = 2.5 * train + torch.tensor([1.0, -3.0, 0.5])
    torch.testing.assert_close(model(moved), 2.5 * model(train) + torch.tensor([1.0, -3.0, 0.5]), atol=1e-4, rtol=1e-4)
    with pytest.raises(ValueError, match=r"expects vertices of shape \(B, 6, 3\), got \(2, 5, 3\)"):
        model(torch.zeros(2, 5, 3))


def test_build_model_unknown_name_lists_known_ones():
    with pytest.raises(ValueError, match=r"unknown model 'cosma_x'.*'fc_ae'.*'pca'"):
        build_model("cosma_x", 10, 3)


def test_bundle_round_trip_gives_identical_outputs(tmp_path):
    sequence = low_rank_sequence("grid")
    models = {"a": build_model("fc_ae", sequence.n_vertices, 3, hidden=[16]),
              "b": build_model("pca", sequence.n_vertices, 3)}
    data = torch.as_tensor(sequence.vertices)
    models["b"].fit(data)
    path = save_model_bundle(tmp_path / "model.pt", models)
    loaded = load_model_bundle(path)
    for name, model in models.items():
        model.eval()
        torch.testing.assert_close(loaded[name](data), model(data))
    assert type(loaded["a"]) is FullyConnectedAutoencoder and loaded["a"].encoder[0].out_features == 16


def test_summarize_reports_mean_std_median_per_group():
    import pandas as pd

    frame = pd.DataFrame({"sequence": ["a", "a", "b", "b", "b"], "rec_err": [1.0, 3.0, 2.0, 2.0, 8.0]})
    overall = summarize(frame, dataset="all")["all"]
    assert overall == {"mean": 3.2, "std": pytest.approx(np.std([1, 3, 2, 2, 8])), "median": 2.0, "n_shapes": 5}
    per_sequence = summarize(frame, by="sequence")
    assert per_sequence["a"]["mean"] == 2.0 and per_sequence["b"]["median"] == 2.0 and per_sequence["b"]["n_shapes"] == 3


def test_shape_key_sums_components_of_one_shape():
    first, second = low_rank_sequence("left", seed=0), low_rank_sequence("right", seed=1)
    models, _ = fit_models([first, second], lambda s: build_model("pca", s.n_vertices, 1), TrainSettings(progress=False))
    per_component = per_shape_errors(models, [first, second], device="cpu")
    joined = per_shape_errors(models, [first, second], shape_key=["step"], device="cpu")
    assert len(per_component) == 12 and len(joined) == 6
    expected = per_component.groupby("step")["rec_err"].sum().to_numpy()
    np.testing.assert_allclose(joined["rec_err"].to_numpy(), expected)
    assert set(joined["n_components"]) == {2} and set(joined["n_vertices"]) == {40}
    # on the irregular mesh itself the model-mesh MSE is RecErr per vertex; summaries carry its mean
    np.testing.assert_allclose(per_component["model_mse"], per_component["rec_err"] / per_component["n_vertices"], rtol=1e-10)
    assert summarize(per_component)["dataset"]["model_mse"] == pytest.approx(per_component["model_mse"].mean())
