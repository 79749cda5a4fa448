"""CCLB-AE (§5.3, Table 5.2): parameter counts, normalization, pooling (Lemma 1), the collection
context, save/load, unseen connectivities and a small end-to-end fit."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import trimesh

from meshae.geometry.normalize import normalize_unit_area
from meshae.models import ConnectivityInfo, build_model
from meshae.models.cclb_ae import CCLBAutoencoder, distance_matrix_loss, normalize_unit_area_torch
from meshae.training import TrainSettings, train_model

SMALL = dict(width=16, n_blocks=1, mlp_hidden=[16], k_eig=24)


def _blob(mesh: trimesh.Trimesh) -> tuple[np.ndarray, np.ndarray]:
    """An asymmetric ellipsoid (distinct eigenvalues, so maps between meshings are well posed)."""
    v = np.asarray(mesh.vertices, dtype=np.float64)
    v = v * np.array([1.0, 0.7, 0.5]) + 0.25 * np.maximum(v[:, :1], 0) ** 2 * np.array([1.0, 0.0, 0.0])
    return v, np.asarray(mesh.faces, dtype=np.int64)


def _frames(vertices: np.ndarray, n_frames: int) -> np.ndarray:
    """A sequence: the blob bent along x by a growing amount (same connectivity, true identity map)."""
    bends = np.linspace(0.0, 0.4, n_frames)
    out = np.repeat(vertices[None], n_frames, axis=0).copy()
    out[:, :, 2] += bends[:, None] * vertices[None, :, 0] ** 2
    return out.astype(np.float32)


@pytest.fixture(scope="module")
def collection():
    ico = _blob(trimesh.creation.icosphere(subdivisions=2))
    uv = _blob(trimesh.creation.uv_sphere(count=[14, 14]))
    return {"ico": (ico[1], _frames(ico[0], 6)), "uv": (uv[1], _frames(uv[0], 6))}


def _model(collection, keys=("ico", "uv"), **params) -> CCLBAutoencoder:
    settings = {**SMALL, "features": 4, "k2": 4, **params}
    model = build_model("cclb_ae", None, settings["features"] * settings["k2"], **settings)
    for key in keys:
        faces, frames = collection[key]
        model.add_connectivity(ConnectivityInfo(key, faces, frames[0]))
    return model


@pytest.mark.parametrize("features, k2, expected", [(40, 26, 933_291), (22, 45, 928_665), (3, 3, 923_782)])
def test_parameter_counts_of_table_5_2(features, k2, expected):
    model = CCLBAutoencoder(latent_dim=features * k2, features=features, k2=k2)
    assert sum(p.numel() for p in model.parameters()) == expected
    if features == 40:
        assert sum(p.numel() for p in model.encoder.parameters()) == 466_472
        assert sum(p.numel() for p in model.decoder.parameters()) == 466_819


def test_latent_dim_must_be_k2_times_features():
    with pytest.raises(ValueError, match="k2 · F"):
        CCLBAutoencoder(latent_dim=100, features=40, k2=26)
    with pytest.raises(ValueError, match="k2 <= k1"):
        CCLBAutoencoder(latent_dim=40, features=4, k2=10, k1=5)


def test_unit_area_normalization_matches_numpy(collection):
    faces, frames = collection["ico"]
    ours, (centre, scale) = normalize_unit_area_torch(torch.as_tensor(frames, dtype=torch.float64), torch.as_tensor(faces))
    reference, params = normalize_unit_area(frames.astype(np.float64), faces)
    np.testing.assert_allclose(ours.numpy(), reference, atol=1e-12)
    np.testing.assert_allclose((ours / scale + centre).numpy(), frames, atol=1e-6)


def test_distance_matrix_loss_is_rigid_invariant_and_positive_otherwise():
    torch.manual_seed(0)
    points = torch.randn(2, 50, 3)
    rotation = torch.linalg.qr(torch.randn(3, 3))[0]
    assert distance_matrix_loss(points, points @ rotation.T + 1.0, max_vertices=20_000) < 1e-7  # float32 round-off
    assert distance_matrix_loss(points, 1.1 * points, max_vertices=20) > 1e-3


def test_collection_context_consistent_across_connectivities(collection):
    """The CCLB is built on the templates; every training frame gets a pooling (k2, n)."""
    model = _model(collection)
    model.setup({key: torch.as_tensor(frames) for key, (_, frames) in collection.items()})
    assert model.cclb_keys == ["ico", "uv"]
    for key, (faces, frames) in collection.items():
        template = model._templates[key]
        assert template.latent_basis.shape == (model.k1, model.k2)
        inputs, _ = model.normalize(torch.as_tensor(frames[:1]), key)
        pooling = model._frame(inputs[0], key).pooling
        assert pooling.shape == (model.k2, frames.shape[1])
    assert np.all(np.diff(model.cclb_eigenvalues) >= -1e-9)


def test_global_pooling_is_the_area_weighted_mean_with_one_sign(collection):
    """Lemma 1 (k1 = k2 = 1): pooling = ± the (area-weighted) vertex mean, one sign for all shapes,
    and unpooling duplicates it with the same sign."""
    model = _model(collection, features=4, k2=1, k1=1)
    model.setup({key: torch.as_tensor(frames) for key, (_, frames) in collection.items()})
    signs = []
    for key, (faces, frames) in collection.items():
        inputs, _ = model.normalize(torch.as_tensor(frames[2:3]), key)
        pooling = model._frame(inputs[0], key).pooling.double()[0]
        areas = model._frame(inputs[0], key).torch_operators.mass.double()
        weights = areas / areas.sum()
        sign = torch.sign(pooling[0])
        torch.testing.assert_close(pooling, sign * weights, rtol=1e-4, atol=1e-7)
        unpooling = model._template(key, torch.device("cpu")).unpooling[:, 0].double()
        torch.testing.assert_close(unpooling, sign * torch.ones_like(unpooling), rtol=1e-4, atol=1e-4)
        signs.append(float(sign))
    assert len(set(signs)) == 1


def test_fit_save_load_and_unseen_connectivity(collection, tmp_path):
    model = _model(collection, keys=("ico",))
    frames = {"ico": torch.as_tensor(collection["ico"][1])}
    result = train_model(model, frames, TrainSettings(epochs=40, batch_size=2, lr=3e-3, threads=1, progress=False))
    losses = [entry["train_loss"] for entry in result.history]
    assert losses[-1] < 0.2 * losses[0]
    with torch.no_grad():
        before = model(frames["ico"], "ico")
    assert before.shape == frames["ico"].shape
    error = torch.sum((before - frames["ico"]) ** 2, dim=-1).mean()
    assert error < 0.2 * torch.sum((frames["ico"] - frames["ico"].mean(1, keepdim=True)) ** 2, dim=-1).mean()

    torch.save(model.state_dict(), tmp_path / "cclb.pt")
    loaded = _model(collection, keys=())
    loaded.load_state_dict(torch.load(tmp_path / "cclb.pt", weights_only=True))
    loaded.eval()
    with torch.no_grad():
        torch.testing.assert_close(loaded(frames["ico"], "ico"), before, rtol=1e-5, atol=1e-6)
        features = loaded.features(frames["ico"], "ico")
        torch.testing.assert_close(loaded.decode_features(features, "ico"), before, rtol=1e-5, atol=1e-6)

    faces, uv_frames = collection["uv"]
    loaded.add_connectivity(ConnectivityInfo("uv", faces, uv_frames[0]))  # unseen: attached by a map
    with torch.no_grad():
        unseen = loaded(torch.as_tensor(uv_frames), "uv")
    assert unseen.shape == uv_frames.shape and torch.isfinite(unseen).all()


def test_unsupervised_frame_maps_are_what_their_reported_error_measures(collection):
    """frame_maps gives each frame's unit-area vertices and a p2p map (one frame vertex per
    template vertex), the same on a second call (the disk cache); frame_map_errors (maps.json's
    figure) is the mean geodesic error of exactly these maps."""
    from meshae.correspondence.maps import geodesic_map_error

    faces, frames = collection["ico"]
    model = _model(collection, keys=("ico",), maps="unsupervised",
                   frame_map_params={"k_init": 10, "k_final": 20, "zoomout_samples": None})
    chosen = torch.as_tensor(frames[[0, 3]])
    maps = model.frame_maps(chosen, "ico")
    n = frames.shape[1]
    assert len(maps) == 2
    for normalized, p2p in maps:
        assert normalized.shape == (n, 3) and p2p.shape == (n,) and 0 <= p2p.min() and p2p.max() < n
        assert trimesh.Trimesh(normalized, faces, process=False).area == pytest.approx(1.0, rel=1e-5)
    assert all((a[1] == b[1]).all() for a, b in zip(maps, model.frame_maps(chosen, "ico")))
    expected = [geodesic_map_error(v, faces, p2p, np.arange(n), n_samples=n) for v, p2p in maps]
    errors = model.frame_map_errors(chosen, "ico", n_samples=n)
    assert errors["frames"] == 2
    assert errors["mean"] == pytest.approx(np.mean(expected)) and errors["max"] == pytest.approx(np.max(expected))
    assert errors["per_frame"] == pytest.approx(expected, abs=1e-5)


def test_oracle_maps_swap_in_the_true_map_for_exactly_the_named_part(collection):
    """The Table 8.8 controls: ``oracle_maps=["pooling"]`` pools as the supervised model does and
    keeps the estimated loss targets; ``["targets"]`` the reverse. The estimated maps here (a crude
    3-eigenfunction descriptor map, no ZoomOut) differ from the truth, so a swap would show."""
    faces, frames = collection["ico"]
    train = {"ico": torch.as_tensor(frames)}
    crude = {"k_init": 3, "k_final": 3, "refine": False}
    contexts = {}
    for name, params in {"supervised": {}, "estimated": {"maps": "unsupervised"},
                         "pooling": {"maps": "unsupervised", "oracle_maps": ["pooling"]},
                         "targets": {"maps": "unsupervised", "oracle_maps": ["targets"]}}.items():
        model = _model(collection, keys=("ico",), frame_map_params=crude, **params)
        model.build_cclb(["ico"])
        inputs, _ = model.normalize(train["ico"][4:5], "ico")
        contexts[name] = model._frame(inputs[0], "ico")
    identity = torch.arange(frames.shape[1])
    estimated = contexts["estimated"]
    assert contexts["supervised"].p2p is None and (estimated.p2p != identity).any()
    assert not torch.allclose(estimated.pooling, contexts["supervised"].pooling, atol=1e-4)
    torch.testing.assert_close(contexts["pooling"].pooling, contexts["supervised"].pooling)
    assert torch.equal(contexts["pooling"].p2p, estimated.p2p)
    torch.testing.assert_close(contexts["targets"].pooling, estimated.pooling)
    assert torch.equal(contexts["targets"].p2p, identity)


def test_reverse_zoomout_reverses_the_target_map_only(collection):
    """``frame_map_params.reverse_zoomout`` turns the frame -> template map (the loss targets) into
    one from a ZoomOut run template -> frame; the pooling's template -> frame map already runs that
    way and stays as without it: both maps of a frame come from ZoomOuts template -> frame."""
    from meshae.correspondence.maps import unsupervised_p2p_map

    faces, frames = collection["ico"]
    params = {"k_init": 4, "k_final": 12, "zoomout_samples": None}
    contexts = {}
    for reverse in (False, True):
        model = _model(collection, keys=("ico",), maps="unsupervised", frame_map_params={**params, "reverse_zoomout": reverse})
        model.build_cclb(["ico"])
        inputs, _ = model.normalize(torch.as_tensor(frames[4:5]), "ico")
        contexts[reverse] = model._frame(inputs[0], "ico")
        template = model._templates["ico"].vertices
    torch.testing.assert_close(contexts[True].pooling, contexts[False].pooling)
    frame = inputs[0].double().numpy()
    reversed_map = unsupervised_p2p_map(frame, faces, template, faces, **params, reverse_zoomout=True, cache=False).p2p
    np.testing.assert_array_equal(contexts[True].p2p.numpy(), reversed_map)


def test_warmed_pooling_maps_leave_training_no_map_to_compute(collection, monkeypatch):
    """warm_pooling_maps (the cclb_maps rule) puts every frame's template -> frame pooling map and
    ``maps.json``'s frame -> template map in the disk cache: a frame's context then computes none."""
    import meshae.correspondence.collection as collection_module

    faces, frames = collection["ico"]
    model = _model(collection, keys=("ico",), maps="unsupervised",
                   frame_map_params={"k_init": 4, "k_final": 12, "zoomout_samples": None, "sample_seed": 7})
    chosen = torch.as_tensor(frames[[2, 5]])
    assert model.warm_pooling_maps(chosen, "ico") == 2  # as cclb_maps runs it: before the CCLB
    model.frame_map_errors(chosen, "ico", n_samples=10)
    model.build_cclb(["ico"])

    def no_new_maps(*args, **kwargs):
        raise AssertionError("a map was computed after warming")

    monkeypatch.setattr(collection_module, "unsupervised_p2p_map", no_new_maps)
    inputs, _ = model.normalize(chosen, "ico")
    for frame in inputs:
        assert model._frame(frame, "ico").p2p is not None
    with pytest.raises(AssertionError, match="after warming"):
        model._frame(model.normalize(torch.as_tensor(frames[[3]]), "ico")[0][0], "ico")


def test_oracle_maps_need_unsupervised_maps_and_known_parts():
    with pytest.raises(ValueError, match="oracle_maps"):
        CCLBAutoencoder(latent_dim=16, features=4, k2=4, oracle_maps=["pooling"])
    with pytest.raises(ValueError, match="oracle_maps"):
        CCLBAutoencoder(latent_dim=16, features=4, k2=4, maps="unsupervised", oracle_maps=["encoder"])
