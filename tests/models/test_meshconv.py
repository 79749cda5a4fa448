"""MeshConv [ZWL+20]: vertex sampling, the spatially varying convolution, the model."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import torch

from meshae.datasets.syn import make_syn
from meshae.models import ConnectivityInfo, MeshConv, build_model
from meshae.models.baselines import meshconv as meshconv_module
from meshae.models.baselines.vertex_sampling import _adjacency, greedy_centers, hop_distances, vertex_sampling_hierarchy
from meshae.nn.vcconv import VariantConv
from meshae.training import TrainSettings, train_model
from meshae.training.bundle import load_model_bundle, save_model_bundle

pytestmark = pytest.mark.usefixtures("one_torch_thread")


@pytest.fixture(scope="module")
def syn():
    sequence = make_syn(n_grid=6, seed=0)[0]
    return sequence, ConnectivityInfo("syn", sequence.faces, sequence.vertices[0])


def _n_parameters(model) -> int:
    return sum(p.numel() for p in model.parameters() if p.requires_grad)


def _hops(faces, n, sources, radius):
    """Plain breadth-first hop distances (reference for the sparse-power version)."""
    neighbours = [set() for _ in range(n)]
    for a, b, c in faces:
        for u, v in ((a, b), (b, c), (c, a)):
            neighbours[u].add(v)
            neighbours[v].add(u)
    out = []
    for s in sources:
        dist, frontier = {s: 0}, [s]
        for hop in range(1, radius + 1):
            frontier = [v for u in frontier for v in neighbours[u] if v not in dist]
            for v in frontier:
                dist.setdefault(v, hop)
        out.append(dist)
    return out


# --------------------------------------------------------------------------- sampling


def test_hop_distances_match_breadth_first_search(syn):
    _, info = syn
    sources = np.array([0, 17, 76, 152])
    distance = hop_distances(_adjacency(info.faces, 153), sources, 2).toarray()
    for row, reference in zip(distance, _hops(info.faces, 153, sources, 2)):
        assert {int(v): int(row[v]) - 1 for v in np.flatnonzero(row)} == reference


def test_centers_are_a_maximal_independent_set_containing_the_latent_vertices(syn):
    _, info = syn
    adjacency = _adjacency(info.faces, 153)
    centers = greedy_centers(adjacency, stride=2, seeds=[5, 100])
    assert {5, 100} <= set(centers.tolist())
    is_center = np.zeros(153, dtype=bool)
    is_center[centers] = True
    coo = adjacency.tocoo()
    assert not np.any(is_center[coo.row] & is_center[coo.col])  # no two centers adjacent
    covered = is_center | (adjacency @ is_center.astype(int) > 0)
    assert covered.all()  # maximal: every other vertex has a center neighbour


def test_every_connected_component_gets_centers():
    faces = np.array([[0, 1, 2], [1, 3, 2], [4, 5, 6]])
    centers = greedy_centers(_adjacency(faces, 8), stride=2, seeds=[0])
    assert 0 in centers and 7 in centers  # an isolated vertex is its own component
    assert len(set(centers.tolist()) & {4, 5, 6}) == 1


def test_hierarchy_tables_are_ordered_receptive_fields(syn):
    _, info = syn
    hierarchy = vertex_sampling_hierarchy(info.faces, 153, levels=2, latent_vertices=[7], cache=False)
    assert hierarchy.sizes == [153, 41, 13]  # from vertex 7 (from vertex 0: 45, 15)
    assert 7 in hierarchy.template_index(2)  # the latent vertex survives both levels
    centers, pool, unpool = hierarchy.centers[0], hierarchy.pool[0], hierarchy.unpool[0]
    np.testing.assert_array_equal(pool[:, 0], centers)  # a center's field starts at itself
    np.testing.assert_array_equal(hierarchy.conv[0][:, 0], np.arange(153))
    reference = _hops(info.faces, 153, centers, 2)
    for row, dist in zip(pool, reference):
        valid = row[row < 153]
        assert set(valid.tolist()) == set(dist)
        assert [dist[v] for v in valid] == sorted(dist[v] for v in valid)  # by hop distance
    # unpool: the centers within 2 hops of every vertex (the transposed relation), none missing
    for v in range(153):
        expected = {i for i, dist in enumerate(reference) if v in dist}
        assert set(unpool[v][unpool[v] < 41].tolist()) == expected and expected


def test_hierarchy_is_cached_by_content(syn, _isolated_cache):
    _, info = syn
    first = vertex_sampling_hierarchy(info.faces, 153)
    assert list((_isolated_cache).glob("vertex-sampling-*.npz"))
    second = vertex_sampling_hierarchy(info.faces, 153)
    for a, b in zip(first.pool, second.pool):
        np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="latent vertices"):
        vertex_sampling_hierarchy(info.faces, 153, latent_vertices=[500], cache=False)


# --------------------------------------------------------------------------- layer


def test_variant_conv_is_the_sum_of_per_vertex_kernels_from_the_basis():
    """y_i = Σ_j (Σ_m α_ijm B_m) x_j + b_i, against an explicit per-vertex loop."""
    torch.manual_seed(0)
    table = np.array([[0, 1, 2, 4], [1, 0, 4, 4], [3, 2, 1, 0]])  # 4 = padding
    layer = VariantConv(2, 3, table, n_in=4, basis_size=5, residual_rate=0.0, activation=False)
    with torch.no_grad():
        layer.bias.normal_()
    x = torch.randn(4, 2, 2)  # (n_in, B, C_in)
    out = layer(x)
    basis = layer.basis.reshape(5, 2, 3)  # (M, C_in, C_out)
    for i in range(3):
        expected = layer.bias[i, 0].expand(2, 3).clone()
        for slot, j in enumerate(table[i]):
            if j == 4:
                continue
            kernel = torch.einsum("m,mio->io", layer.coefficients[i, slot], basis)
            expected = expected + x[j] @ kernel
        torch.testing.assert_close(out[i], expected)


def test_resampling_residual_keeps_constants_and_identity_residual_passes_through():
    torch.manual_seed(0)
    table = np.array([[0, 1, 2], [2, 3, 4], [4, 5, 5]])  # 5 pads
    layer = VariantConv(4, 4, table, n_in=5, residual_rate=0.64, activation=False)
    with torch.no_grad():
        layer.basis.zero_()
    out = layer(torch.full((5, 3, 4), 2.5))
    torch.testing.assert_close(out, torch.full((3, 3, 4), 0.8 * 2.5))  # sqrt(r) · (density-weighted mean of a constant)
    ring = np.array([[0, 1], [1, 0]])
    same = VariantConv(4, 4, ring, n_in=2, residual_rate=0.64, activation=False)
    assert same.density is None and same.residual_map is None
    with torch.no_grad():
        same.basis.zero_()
    x = torch.randn(2, 3, 4)
    torch.testing.assert_close(same(x), 0.8 * x)


# --------------------------------------------------------------------------- model


def test_forward_backward_shapes_code_size_and_features(syn):
    sequence, info = syn
    torch.manual_seed(0)
    model = build_model("meshconv", 153, 9)
    assert _n_parameters(model) == 0
    model.add_connectivity(info)
    assert model.hierarchy.sizes == [153, 45, 15] and model.code_size == 9 * 15
    frames = torch.as_tensor(sequence.vertices[:4])
    reconstruction, latent = model.autoencode(frames)
    assert reconstruction.shape == (4, 153, 3) and latent.shape == (4, 135)
    model.training_loss(frames).backward()
    grads = [p.grad for p in model.parameters()]
    assert all(g is not None and torch.isfinite(g).all() for g in grads)
    features = model.features(frames)
    assert features.shape == (4, 1, 139)  # code, mean (3), std (1)
    torch.testing.assert_close(model.decode_features(features), reconstruction)


def test_parameter_counts_for_syn_and_the_horse(syn, shared_data):
    """SYN (153 → 45 → 15 vertices; code 9 · 15): 519,006 learnable parameters; the GALLOP horse
    (8,431 → 2,274 → 442; code 9 · 442, the thesis's 9 · 454): 9,644,525. Most of them are the
    per-vertex coefficients ``n_out · N · M`` of the layers on the full mesh (horse: 8,431 · 15 · 17
    twice, N = 15 being the largest one ring, padded as the authors'). Table 8.1's 4,076,917 are
    for FAUST (6,890 vertices), which we do not have."""
    _, info = syn
    model = build_model("meshconv", 153, 9)
    model.add_connectivity(info)
    assert _n_parameters(model) == 519_006
    data = np.load(shared_data / "gallop" / "irregular" / "horse_gallop.npz")
    horse = build_model("meshconv", 8431, 9)
    horse.add_connectivity(ConnectivityInfo("horse", data["faces"], data["vertices"][0]))
    assert horse.hierarchy.sizes == [8431, 2274, 442] and horse.code_size == 9 * 442
    assert _n_parameters(horse) == 9_644_525


def test_bundle_round_trip_reconstructs_identically_without_recomputing(syn, tmp_path, monkeypatch):
    sequence, info = syn
    torch.manual_seed(0)
    model = build_model("meshconv", 153, 9)
    model.add_connectivity(info)
    model.eval()
    frames = torch.as_tensor(sequence.vertices[:5])
    with torch.no_grad():
        expected = model(frames)
    path = save_model_bundle(tmp_path / "model.pt", {"syn": model})

    def refuse(*args, **kwargs):
        raise AssertionError("a loaded model must take its sampling from the state dict")

    monkeypatch.setattr(meshconv_module, "vertex_sampling_hierarchy", refuse)
    loaded = load_model_bundle(path)["syn"]
    assert isinstance(loaded, MeshConv) and loaded.hierarchy.sizes == [153, 45, 15]
    with torch.no_grad():
        torch.testing.assert_close(loaded(frames), expected, rtol=0, atol=0)


def test_training_beats_the_mean_shape():
    """300 Adam steps (75 epochs of 32 frames, batch 8, lr 3e-3) on a deforming icosphere (162 →
    42 → 12 vertices, code 2 · 12): the training RecErr ends below a tenth of the mean shape's
    (measured: 0.010 of it)."""
    import trimesh

    mesh = trimesh.creation.icosphere(subdivisions=2)
    rng = np.random.default_rng(0)
    x, y, z = mesh.vertices.T
    frames = torch.as_tensor(np.stack([np.stack([x * (1 + a * z), y + b * np.sin(2 * x), z * (1 + c) + 0.2 * a * x * y], 1)
                                       for a, b, c in rng.uniform(-0.3, 0.3, size=(32, 3))]), dtype=torch.float32)
    torch.manual_seed(0)
    model = build_model("meshconv", 162, 2)
    model.add_connectivity(ConnectivityInfo("sphere", mesh.faces, frames[0].numpy()))
    assert model.hierarchy.sizes == [162, 42, 12]
    train_model(model, frames, TrainSettings(epochs=75, batch_size=8, lr=3e-3, seed=0, progress=False))
    with torch.no_grad():
        reconstruction = model(frames)
    rec_err = float(((reconstruction - frames) ** 2).sum(-1).sum(-1).mean())
    mean_err = float(((frames.mean(0) - frames) ** 2).sum(-1).sum(-1).mean())
    assert rec_err < 0.1 * mean_err, (rec_err, mean_err)


def test_config_composes_and_the_size_limit_drops_large_connectivities(syn):
    from types import SimpleNamespace

    from meshae.run.config import compose_config
    from meshae.run.steps import _within_size_limit, model_kwargs

    cfg = compose_config(["dataset=gallop", "model=meshconv"])
    assert cfg.model.latent_dim == 9 and cfg.model.max_vertices == 30000
    kwargs = model_kwargs(cfg)
    assert "max_vertices" not in kwargs and kwargs["basis_size"] == 17
    assert isinstance(build_model("meshconv", 153, cfg.model.latent_dim, **kwargs), MeshConv)
    members = [SimpleNamespace(name=name, sequence=SimpleNamespace(n_vertices=n))
               for name, n in (("horse", 8431), ("camel", 21887), ("elephant", 42321))]
    assert [m.name for m in _within_size_limit(cfg, members)] == ["horse", "camel"]
    cfg.model.max_vertices = 100
    with pytest.raises(ValueError, match="no connectivity"):
        _within_size_limit(cfg, members)

