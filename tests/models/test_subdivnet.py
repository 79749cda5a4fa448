"""The SubdivNet autoencoder (§8.5, Table 8.11): :mod:`meshae.models.baselines.subdivnet`."""

from __future__ import annotations

import io

import numpy as np
import pytest
import torch
import trimesh

from meshae.models import ConnectivityInfo, build_model
from meshae.models.baselines.subdivnet import (
    SubdivNetAutoencoder,
    face_neighbors,
    subdiv_pool,
    subdiv_unpool,
    subdivision_levels,
    subdivnet_parameter_count,
)
from meshae.remesh.subdivide import subdivide


def _icosahedron_sr(level: int = 2):
    ico = trimesh.creation.icosahedron()
    return subdivide(ico.vertices, ico.faces, level)


def _info(sr, key: str = "ico") -> ConnectivityInfo:
    return ConnectivityInfo(key, sr.faces, sr.vertices, patch_vertices=sr.patch_vertices, level=sr.level)


def _model(sr, latent_dim: int = 16, **kwargs) -> SubdivNetAutoencoder:
    torch.manual_seed(0)
    model = build_model("subdivnet", sr.n_vertices, latent_dim, **kwargs)
    model.add_connectivity(_info(sr))
    return model


def _strip(nx: int = 5, ny: int = 10):
    """An open, flat mesh of ``2 nx ny`` triangles (a boundary everywhere around it)."""
    xs, ys = np.meshgrid(np.arange(nx + 1, dtype=float), np.arange(ny + 1, dtype=float), indexing="ij")
    vertices = np.stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)], axis=1)
    idx = np.arange((nx + 1) * (ny + 1)).reshape(nx + 1, ny + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return vertices, faces


def test_forward_backward_and_output_shape():
    sr = _icosahedron_sr(2)
    model = _model(sr)
    frames = torch.tensor(sr.vertices, dtype=torch.float32)[None].repeat(3, 1, 1)
    out, latent = model.autoencode(frames)
    assert out.shape == (3, sr.n_vertices, 3) and latent.shape == (3, 16)
    model.training_loss(frames).backward()
    assert all(p.grad is not None and torch.isfinite(p.grad).all() for p in model.parameters())
    features = model.features(frames)
    assert torch.allclose(model.decode_features(features), out, atol=1e-6)
    with pytest.raises(ValueError, match="expects vertices"):
        model(frames[:, :-1])


def test_neighbors_are_the_edge_adjacent_faces_and_boundary_pads_with_self():
    sr = _icosahedron_sr(2)
    faces = subdivision_levels(sr.patch_vertices, 2, 2)[0]
    nbr = face_neighbors(faces)
    for f in range(len(faces)):
        for k in range(3):
            edge = {faces[f, k], faces[f, (k + 1) % 3]}
            g = nbr[f, k]
            assert g != f and edge <= set(faces[g].tolist())
    vertices, strip = _strip(2, 2)
    nbr = face_neighbors(strip)
    is_self = nbr == np.arange(len(strip))[:, None]
    assert is_self.sum() == 8  # the 8 boundary edges of a 2 x 2 quad grid
    for f, k in zip(*np.nonzero(~is_self)):
        assert {strip[f, k], strip[f, (k + 1) % 3]} <= set(strip[nbr[f, k]].tolist())


def test_pooling_merges_the_four_children_and_unpooling_copies_back():
    sr = _icosahedron_sr(3)  # midpoint subdivision: each base face stays flat
    levels = subdivision_levels(sr.patch_vertices, 3, 3)
    assert [len(f) for f in levels] == [1280, 320, 80, 20]
    assert np.array_equal(levels[-1], sr.base_faces)
    positions = torch.tensor(sr.vertices)
    for fine, coarse in zip(levels[:-1], levels[1:]):
        # the four children of coarse face q (faces 4q..4q+3) tile it: their corners contain its corners
        for q in range(len(coarse)):
            assert set(coarse[q].tolist()) <= set(fine[4 * q:4 * q + 4].ravel().tolist())
        centroid_fine = positions[torch.as_tensor(fine)].mean(dim=1).T[None]  # (1, 3, F)
        centroid_coarse = positions[torch.as_tensor(coarse)].mean(dim=1).T[None]
        pooled = subdiv_pool(centroid_fine)
        assert torch.allclose(pooled, centroid_coarse, atol=1e-12)  # mean of the 4 children = parent centroid
        x = torch.randn(2, 5, len(fine), dtype=torch.float64)
        assert torch.allclose(subdiv_pool(x), x.reshape(2, 5, -1, 4).mean(-1))
        unpooled = subdiv_unpool(pooled)
        assert unpooled.shape == centroid_fine.shape
        assert torch.equal(unpooled.reshape(1, 3, -1, 4), pooled[..., None].expand(1, 3, -1, 4))


def test_face_to_vertex_averaging_keeps_a_linear_field():
    sr = _icosahedron_sr(2)
    network = _model(sr).network
    rng = np.random.default_rng(0)
    A, b = torch.tensor(rng.normal(size=(3, 3)), dtype=torch.float32), torch.tensor(rng.normal(size=3), dtype=torch.float32)
    field = torch.tensor(sr.vertices, dtype=torch.float32) @ A.T + b
    per_face = network.vertices_to_faces(field[None])  # (1, 9, F): each face's copy of the field
    assert per_face.shape == (1, 9, sr.n_faces)
    assert torch.allclose(network.faces_to_vertices(per_face)[0], field, atol=1e-6)
    # differing copies are averaged: a vertex gets the mean of the values of its faces
    noise = torch.randn_like(per_face)
    averaged = network.faces_to_vertices(per_face + noise) - field
    faces = network.faces.numpy()
    v = int(faces[0, 0])
    copies = [noise[0, 3 * k:3 * k + 3, f] for f, k in zip(*np.nonzero(faces == v))]
    assert torch.allclose(averaged[0, v], torch.stack(copies).mean(0), atol=1e-5)


def test_save_load_round_trip_reconstructs_identically():
    sr = _icosahedron_sr(2)
    model = _model(sr).eval()
    frames = torch.tensor(sr.vertices, dtype=torch.float32)[None] * torch.tensor([1.0, 0.8, 1.2])
    expected = model(frames)
    buffer = io.BytesIO()
    torch.save(model.state_dict(), buffer)
    buffer.seek(0)
    loaded = build_model("subdivnet", sr.n_vertices, 16)
    loaded.load_state_dict(torch.load(buffer, weights_only=True))
    assert torch.equal(loaded.eval()(frames), expected)
    # loading into a model that already has the mesh keeps its layers (resuming keeps the optimizer's hold)
    layers = model.network
    model.load_state_dict(loaded.state_dict())
    assert model.network is layers


def test_rejects_a_mesh_without_patch_table_or_a_second_connectivity():
    sr = _icosahedron_sr(2)
    model = build_model("subdivnet", sr.n_vertices, 8)
    with pytest.raises(ValueError, match="semi-regular"):
        model.add_connectivity(ConnectivityInfo("ico", sr.faces, sr.vertices))
    model.add_connectivity(_info(sr))
    with pytest.raises(ValueError, match="one connectivity"):
        model.add_connectivity(_info(sr, "other"))
    with pytest.raises(ValueError, match="at most 1"):
        build_model("subdivnet", _icosahedron_sr(1).n_vertices, 8).add_connectivity(_info(_icosahedron_sr(1)))


def test_training_beats_the_mean_shape():
    """200 Adam steps on 16 stretched and bent icosphere frames: the error falls to 0.078 of the
    mean shape's (recorded on CPU, one thread; asserted with margin)."""
    sr = _icosahedron_sr(2)
    base = torch.tensor(sr.vertices, dtype=torch.float32)
    t = torch.linspace(-1.0, 1.0, 16)[:, None]
    frames = base[None].repeat(16, 1, 1)
    frames[..., 0] = frames[..., 0] * (1.0 + 0.4 * t)  # stretch
    frames[..., 2] = frames[..., 2] + 0.5 * t * frames[..., 0] ** 2  # bend
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        model = _model(sr, latent_dim=8)
        optimizer = torch.optim.Adam(model.parameters(), lr=3e-3)
        for _ in range(200):
            optimizer.zero_grad()
            model.training_loss(frames).backward()
            optimizer.step()
        with torch.no_grad():
            error = model.loss(frames, model(frames)).item()
    finally:
        torch.set_num_threads(threads)
    mean_error = model.loss(frames, frames.mean(0, keepdim=True).expand_as(frames)).item()
    assert error < 0.2 * mean_error, (error, mean_error)


def test_parameter_count_matches_table_8_11():
    """Table 8.11 / 8.1: 19,675,855 with 100 base faces at rl = 4 (25,600 faces, 1,600 after two
    poolings) and hr = 1024; the count is ``5,455 + 196,704 nb`` (module docstring)."""
    vertices, faces = _strip(5, 10)
    sr = subdivide(vertices, faces, 4)  # an open SR mesh: boundary faces pad with themselves
    assert sr.n_faces == 25600
    model = build_model("subdivnet", sr.n_vertices, 1024)
    model.add_connectivity(_info(sr, "strip"))
    n_params = sum(p.numel() for p in model.parameters() if p.requires_grad)
    assert n_params == 19_675_855 == subdivnet_parameter_count(100, 4, 1024)
    layers = {name: p.numel() for name, p in model.network.named_parameters()}
    convs = [layers[f"{part}.conv2d.weight"] + layers[f"{part}.conv2d.bias"]
             for part in ("encoder.0", "encoder.1", "decoder.0", "decoder.1", "output")]
    assert convs == [592, 390, 800, 2064, 585]  # Table 8.11, row by row
    assert layers["to_latent.weight"] + layers["to_latent.bias"] == 9_831_424
    assert layers["from_latent.weight"] + layers["from_latent.bias"] == 9_840_000
    with torch.no_grad():
        assert model(torch.tensor(sr.vertices, dtype=torch.float32)[None]).shape == (1, sr.n_vertices, 3)
    # the small test mesh: 20 base faces at rl = 2, hr = 16 (coarsest level: the 20 base faces)
    assert sum(p.numel() for p in _model(_icosahedron_sr(2)).parameters()) == 8_407 == subdivnet_parameter_count(20, 2, 16)


def test_subdivnet_trains_per_sr_connectivity_through_fit_models():
    """fit_models builds a per-connectivity SR model for the SR mesh (not the irregular one) and
    the evaluation carries its reconstruction back to the irregular mesh."""
    import numpy as np

    from meshae.datasets.syn import SYN_SUBDIVISIONS, make_syn, triangle_grid
    from meshae.models.base import build_model
    from meshae.remesh.collection import native_semiregular, patch_table_of_grid
    from meshae.studies.reconstruction import CollectionMember, fit_models, per_shape_errors
    from meshae.training import TrainSettings

    sequence = make_syn(n_grid=4, seed=0)[0]
    table = patch_table_of_grid(triangle_grid(SYN_SUBDIVISIONS)[0], 4)
    member = CollectionMember(sequence, native_semiregular(sequence, table, 4))
    models, histories = fit_models([member], lambda seq: build_model("subdivnet", seq.n_vertices, 8),
                                   TrainSettings(epochs=2, batch_size=8, device="cpu", progress=False))
    assert list(models.per_sequence) == [sequence.name] and len(histories[sequence.name]) == 2
    errors = per_shape_errors(models, [member], device="cpu")
    assert len(errors) == len(sequence.indices("test")) and np.isfinite(errors["rec_err"]).all()
