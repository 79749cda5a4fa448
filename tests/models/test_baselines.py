"""CoMA and Neural3DMM (meshae.models.baselines): the sampling hierarchy they share, spirals,
forward/backward, parameter counts, save/load, and training through the shared loop."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from meshae.datasets.syn import make_syn, triangle_grid
from meshae.models import CoMA, ConnectivityInfo, Neural3DMM, build_model
from meshae.models.baselines import neural3dmm as neural3dmm_module
from meshae.models.baselines import sampling as sampling_module
from meshae.models.baselines.coma import MeshChebConv, scaled_mesh_laplacian
from meshae.models.baselines.neural3dmm import ordered_one_rings, spiral_table
from meshae.models.baselines.sampling import mesh_edges, mesh_hierarchy
from meshae.training import TrainSettings, train_model
from meshae.training.bundle import load_model_bundle, save_model_bundle

pytestmark = pytest.mark.usefixtures("one_torch_thread")

# SYN (§7.1.4) has 153 vertices; factor 4 per level leaves 153 -> 39 -> 10 -> 3 and cannot go
# on, so these tests (like Table 8.5's CoMA, whose 25,901 parameters mean a 10-vertex coarsest
# level) use factor 2: 153 -> 77 -> 39 -> 20 -> 10.
SYN_FACTORS = (2, 2, 2, 2)
SYN_SIZES = [153, 77, 39, 20, 10]


@pytest.fixture(scope="module")
def syn():
    sequence = make_syn(n_grid=6, seed=0)[0]  # 36 bent triangles
    return sequence, ConnectivityInfo("syn", sequence.faces, sequence.vertices[0])


def _model(name, info, latent_dim=10, **params):
    torch.manual_seed(0)
    model = build_model(name, info.n_vertices, latent_dim, downsampling_factors=SYN_FACTORS, **params)
    model.add_connectivity(info)
    return model


def _n_parameters(model) -> int:
    return sum(p.numel() for p in model.parameters() if p.requires_grad)


# --------------------------------------------------------------------------- sampling


def test_sampling_matrices_have_the_level_sizes_and_keep_constants(syn):
    sequence, info = syn
    hierarchy = mesh_hierarchy(info.template, info.faces, SYN_FACTORS)
    assert hierarchy.sizes == SYN_SIZES
    for level in range(hierarchy.n_levels):
        fine, coarse = hierarchy.sizes[level], hierarchy.sizes[level + 1]
        down, up = hierarchy.down_matrix(level), hierarchy.up_matrix(level)
        assert down.shape == (coarse, fine) and up.shape == (fine, coarse)
        np.testing.assert_allclose(down @ np.ones(fine), 1.0)  # a constant stays constant
        np.testing.assert_allclose(up @ np.ones(coarse), 1.0, atol=1e-12)
        assert down.nnz == coarse and up.min() >= 0
        # kept vertices stay where they were and come back exactly
        kept = hierarchy.kept[level]
        np.testing.assert_array_equal(hierarchy.vertices[level + 1], hierarchy.vertices[level][kept])
        np.testing.assert_allclose((up @ down)[kept][:, kept].toarray(), np.eye(coarse), atol=1e-12)
    # up-sampling the coarse template lands near the fine one: on average within a tenth of a fine
    # edge (1/16), at worst one edge (a boundary vertex cut off with a corner of the polygon)
    gap = np.linalg.norm(hierarchy.up_matrix(0) @ hierarchy.vertices[1] - hierarchy.vertices[0], axis=1)
    assert gap.mean() < 0.1 / 16 and gap.max() < 1.01 / 16


def test_hierarchy_is_cached_by_content_and_refuses_too_few_vertices(syn, _isolated_cache):
    _, info = syn
    first = mesh_hierarchy(info.template, info.faces, (2, 2))
    assert list(_isolated_cache.glob("mesh-sampling-*.npz"))
    again = mesh_hierarchy(info.template, info.faces, (2, 2))
    for a, b in zip(first.up_weight, again.up_weight):
        np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match=r"level 4 .* sizes so far \[153, 39, 10, 3\].*at least 3 vertices"):
        mesh_hierarchy(info.template, info.faces, (4, 4, 4, 4))


def test_decimation_survives_non_manifold_faces(syn):
    """The camel has doubled faces (26 non-manifold edges): split before libigl, merged after."""
    _, info = syn
    faces = np.concatenate([info.faces, info.faces[:5, ::-1]])  # five faces doubled, opposite orientation
    hierarchy = mesh_hierarchy(info.template, faces, (2, 2), cache=False)
    assert hierarchy.sizes == [153, 77, 39]
    assert hierarchy.faces[1].max() < 77 and np.unique(hierarchy.faces[1]).size == 77


# --------------------------------------------------------------------------- spirals


def test_one_rings_are_counter_clockwise_and_complete():
    bary, faces = triangle_grid(16)
    flat = bary @ np.array([[0.0, 0.0], [1.0, 0.0], [0.5, np.sqrt(3) / 2]])
    fans, valence = ordered_one_rings(faces, len(flat))
    edges = mesh_edges(faces)
    np.testing.assert_array_equal(valence, np.bincount(edges.ravel(), minlength=len(flat)))
    interior = valence == 6
    ring = fans[interior]
    offsets = flat[ring] - flat[interior][:, None, :]
    angles = np.arctan2(offsets[..., 1], offsets[..., 0])
    turns = (np.diff(np.concatenate([angles, angles[:, :1]], axis=1), axis=1) % (2 * np.pi))
    np.testing.assert_allclose(turns, np.pi / 3, atol=1e-9)  # six steps of +60 degrees: counter-clockwise


def test_spiral_starts_at_its_vertex_towards_the_reference_and_has_the_configured_length(syn):
    _, info = syn
    vertices = info.template.astype(np.float64)
    table = spiral_table(vertices, info.faces, vertices[0], rings=2, dilation=1, length=13)
    assert table.shape == (153, 13)
    np.testing.assert_array_equal(table[:, 0], np.arange(153))
    # interior vertex 60 = grid point (12, 3): its one-ring counter-clockwise, starting at 59, the
    # neighbour on its shortest path to the reference vertex 0 (a corner); then the second ring
    np.testing.assert_array_equal(table[60, :7], [60, 59, 45, 46, 61, 74, 73])
    assert set(table[60, 7:]) <= set(range(153)) and len(set(table[60])) == 13
    # the corner has two neighbours and four second-ring vertices: padded with the dummy 153
    np.testing.assert_array_equal(table[0, 7:], 153)
    model = _model("neural3dmm", info, spiral_lengths=[9, 8, 7, 6])
    assert model.spiral_sizes == [9, 8, 7, 6]
    assert all(np.array_equal(t[:, 0], np.arange(len(t))) for t in model.spirals)



@pytest.mark.parametrize("channels", [(16, 3), (3, 16)])
def test_spiral_conv_is_the_linear_map_of_the_gathered_spiral_in_either_order(channels):
    """Both orders of SpiralConv (project first for C_out < C_in) equal the reference: the
    spiral's features concatenated, the dummy vertex reading zeros, through the one Linear."""
    from meshae.models.baselines.neural3dmm import SpiralConv

    torch.manual_seed(0)
    c_in, c_out = channels
    spirals = np.array([[0, 1, 2, 5], [1, 2, 0, 5], [2, 0, 1, 3], [3, 4, 5, 5], [4, 3, 2, 1]])  # 5: dummy
    conv = SpiralConv(c_in, c_out, spirals)
    assert conv.project_first == (c_out < c_in)
    x = torch.randn(2, 5, c_in, dtype=torch.float64, requires_grad=True)
    conv = conv.double()
    padded = torch.cat([x, torch.zeros(2, 1, c_in, dtype=torch.float64)], dim=1)
    reference = conv.linear(padded[:, torch.as_tensor(spirals)].reshape(2, 5, -1))
    out = conv(x)
    torch.testing.assert_close(out, reference)
    grad_out = torch.randn_like(out)
    grads = torch.autograd.grad(out, [x, conv.linear.weight], grad_out)
    expected = torch.autograd.grad(reference, [x, conv.linear.weight], grad_out)
    for got, want in zip(grads, expected):
        torch.testing.assert_close(got, want)


# --------------------------------------------------------------------------- models


@pytest.mark.parametrize("name", ["coma", "neural3dmm"])
def test_forward_backward_shapes_and_features_round_trip(name, syn):
    sequence, info = syn
    model = _model(name, info)
    frames = torch.as_tensor(sequence.vertices[:4])
    reconstruction, latent = model.autoencode(frames)
    assert reconstruction.shape == (4, 153, 3) and latent.shape == (4, 10)
    model.training_loss(frames).backward()
    grads = [p.grad for p in model.parameters()]
    assert all(g is not None and torch.isfinite(g).all() for g in grads)
    assert sum(float(g.abs().sum()) for g in grads) > 0
    features = model.features(frames)
    assert features.shape == (4, 1, 14)  # code, mean (3), std (1)
    torch.testing.assert_close(model.decode_features(features), reconstruction)
    with pytest.raises(ValueError, match=r"expects vertices of shape \(B, 153, 3\)"):
        model(frames[:, :100])


@pytest.mark.parametrize("name", ["coma", "neural3dmm"])
def test_l1_loss_is_the_mean_absolute_coordinate_error(name, syn):
    sequence, info = syn
    frames = torch.as_tensor(sequence.vertices[:3])
    model = _model(name, info, loss="l1")
    with torch.no_grad():
        reconstruction = model(frames)
        difference = (reconstruction - frames).numpy()
        assert float(model.loss(frames, reconstruction)) == pytest.approx(np.abs(difference).mean(), rel=1e-5)
        mse = _model(name, info)  # same seed, same weights: only the loss differs
        assert float(mse.loss(frames, reconstruction)) == pytest.approx((difference ** 2).sum(-1).mean(), rel=1e-5)
    with pytest.raises(ValueError, match=r"loss must be one of \('mse', 'l1'\), got 'l2'"):
        _model(name, info, loss="l2")


def test_models_need_their_mesh_and_keep_to_one_connectivity(syn):
    _, info = syn
    model = build_model("coma", 153, 10, downsampling_factors=SYN_FACTORS)
    assert _n_parameters(model) == 0
    with pytest.raises(RuntimeError, match="add_connectivity"):
        model.embed(torch.zeros(1, 153, 3))
    model.add_connectivity(info)
    with pytest.raises(ValueError, match="one connectivity"):
        model.add_connectivity(ConnectivityInfo("other", info.faces, info.template))
    assert list(model.connectivities) == ["syn"]


def test_parameter_counts_for_syn(syn):
    """Learnable parameters for the SYN triangle (153 vertices, hr = 10, factors 2: 10 coarse vertices).

    CoMA: 25,901 — Table 8.5's number. Convolutions ``K·C_in·C_out + C_out`` with K = 6: encoder
    3→16→16→16→32 (6,512), decoder 32→32→16→16→16 and 16→3 (12,659); the FC layers
    ``32·n_4·hr + hr`` and ``hr·32·n_4 + 32·n_4`` with ``n_4 = 10`` (6,730). The count depends on
    the mesh only through ``n_4``, and the thesis's matches ``n_4 = 10``.

    Neural3DMM: 194,221 — no thesis number (it did not run Neural3DMM on SYN). Spiral
    convolutions ``L·C_in·C_out + C_out`` with the spiral lengths ``int(mean + 2 std)`` of the
    levels, ``(11, 11, 7, 7)`` here (2 rings dilated by 2 on the two finest levels, 1 ring on the
    others): encoder 3→16→32→64→128 (77,840 weights + 240 biases), decoder 128→64→32→32→16 and
    16→3 on the lengths 7, 7, 11, 11, 11 (89,104 + 147), FC layers ``128·n_4·hr + hr`` (12,810)
    and ``hr·128·n_4 + 128·n_4`` (14,080) with ``n_4 = 10``. Without the authors' dummy vertex in
    the FC layers (see :mod:`meshae.models.baselines.neural3dmm`).
    """
    _, info = syn
    coma = _model("coma", info)
    assert coma.hierarchy.sizes == SYN_SIZES
    assert _n_parameters(coma) == 25_901 == 19_171 + 64 * 10 * 10 + 32 * 10 + 10
    neural = _model("neural3dmm", info)
    assert neural.spiral_sizes == [11, 11, 7, 7]
    assert _n_parameters(neural) == 194_221
    with pytest.raises(ValueError, match="one entry per downsampling factor"):
        build_model("coma", 153, 10, channels=[16, 32], downsampling_factors=SYN_FACTORS)


def test_parameter_counts_for_the_horse(shared_data):
    """GALLOP horse (8,431 vertices -> 2,108, 527, 132, 33 with factor 4), Table 8.1's hr:
    CoMA 19,171 + 64·33·100 + 32·33 + 100 = 231,527; Neural3DMM (spiral lengths 12, 13, 9, 9)
    8,867,971 (Table 8.1 lists FAUST only: 192,935 and 7,558,147)."""
    from meshae.datasets.gallop import load_gallop

    horse = load_gallop(shared_data / "gallop", animals=["horse"])[0]
    info = ConnectivityInfo("horse", horse.faces, horse.vertices[0])
    coma = build_model("coma", horse.n_vertices, 100)
    coma.add_connectivity(info)
    assert coma.hierarchy.sizes == [8431, 2108, 527, 132, 33]
    assert _n_parameters(coma) == 231_527
    neural = build_model("neural3dmm", horse.n_vertices, 1024)
    neural.add_connectivity(info)
    assert neural.spiral_sizes == [12, 13, 9, 9]
    assert _n_parameters(neural) == 8_867_971


@pytest.mark.filterwarnings("ignore:`torch.jit.script` is deprecated:DeprecationWarning")  # torch_geometric's import
def test_sparse_and_torch_geometric_chebyshev_convolutions_agree(syn):
    """The sparse backend with L̂ in COO and in CSR (the layout CoMA holds), and torch_geometric's."""
    _, info = syn
    edges = mesh_edges(info.faces)
    lhat = scaled_mesh_laplacian(edges, 153)
    x = torch.randn(153, 4, 16)  # node-major (n, B, C)
    for c_in, c_out in [(16, 32), (16, 3)]:  # direct recursion and Clenshaw
        torch.manual_seed(1)
        coo = MeshChebConv(c_in, c_out, 6)
        csr = MeshChebConv(c_in, c_out, 6)
        pyg = MeshChebConv(c_in, c_out, 6, backend="pyg")
        csr.load_state_dict(coo.state_dict())
        pyg.load_state_dict(coo.state_dict())
        outputs, grads = [], []
        for conv, matrix, extra in [(pyg, lhat, (torch.as_tensor(edges.T.copy()),)), (coo, lhat, ()),
                                    (csr, lhat.to_sparse_csr(), ())]:
            inputs = x[..., :c_in].clone().requires_grad_(True)
            out = conv(inputs, matrix, *extra)
            (out * torch.linspace(-1, 1, out.numel()).reshape(out.shape)).sum().backward()
            outputs.append(out.detach())
            grads.append([inputs.grad, *(p.grad for p in conv.parameters())])
        for output, grad in zip(outputs[1:], grads[1:]):
            torch.testing.assert_close(output, outputs[0], atol=1e-5, rtol=1e-4)
            for mine, theirs in zip(grad, grads[0]):  # the symmetric sparse product's backward too
                torch.testing.assert_close(mine, theirs, atol=1e-4, rtol=1e-4)


@pytest.mark.parametrize("name", ["coma", "neural3dmm"])
def test_bundle_round_trip_reconstructs_identically_without_recomputing(name, syn, tmp_path, monkeypatch):
    sequence, info = syn
    model = _model(name, info).eval()
    frames = torch.as_tensor(sequence.vertices[:5])
    with torch.no_grad():
        expected = model(frames)
    path = save_model_bundle(tmp_path / "model.pt", {"syn": model})

    def refuse(*args, **kwargs):
        raise AssertionError("a loaded model must take its hierarchy and spirals from the state dict")

    monkeypatch.setattr(sampling_module, "mesh_hierarchy", refuse)
    monkeypatch.setattr(neural3dmm_module, "spiral_table", refuse)
    loaded = load_model_bundle(path)["syn"]
    assert type(loaded) is type(model) and loaded.hierarchy.sizes == SYN_SIZES
    with torch.no_grad():
        torch.testing.assert_close(loaded(frames), expected, rtol=0, atol=0)


def test_loading_its_own_state_keeps_the_parameters_an_optimizer_holds(syn):
    """Resuming (the loop builds the optimizer, then loads the checkpoint) must fill the existing
    parameters, not rebuild the network from the saved mesh."""
    _, info = syn
    model, other = _model("neural3dmm", info), _model("neural3dmm", info)
    with torch.no_grad():
        for p in other.parameters():
            p.add_(1.0)
    before = [id(p) for p in model.parameters()]
    model.load_state_dict(other.state_dict())
    assert [id(p) for p in model.parameters()] == before
    for mine, theirs in zip(model.parameters(), other.parameters()):
        torch.testing.assert_close(mine, theirs, rtol=0, atol=0)


def _deforming_sphere(count: int, seed: int = 0):
    """A tiny deforming mesh sequence: an icosphere (162 vertices) under random smooth bends and stretches."""
    import trimesh

    mesh = trimesh.creation.icosphere(subdivisions=2)
    rng = np.random.default_rng(seed)
    x, y, z = mesh.vertices.T
    frames = []
    for a, b, c in rng.uniform(-0.3, 0.3, size=(count, 3)):
        frames.append(np.stack([x * (1 + a * z), y + b * np.sin(2 * x), z * (1 + c) + 0.2 * a * x * y], axis=1))
    frames = torch.as_tensor(np.stack(frames), dtype=torch.float32)
    return frames, ConnectivityInfo("sphere", mesh.faces, frames[0].numpy())


@pytest.mark.parametrize("name", ["coma", "neural3dmm"])
def test_training_beats_the_mean_shape(name):
    """300 Adam steps (75 epochs of 32 frames, batch 8, lr 3e-3) through the shared loop: the
    training RecErr (eq. 8.1) ends at least five times below that of the mean shape (measured:
    CoMA 0.104, Neural3DMM 0.103 of it; both start about 30 times above it)."""
    frames, info = _deforming_sphere(32)
    torch.manual_seed(0)
    model = build_model(name, info.n_vertices, 8, downsampling_factors=SYN_FACTORS)
    model.add_connectivity(info)
    assert model.hierarchy.sizes == [162, 81, 41, 21, 11]
    train_model(model, frames, TrainSettings(epochs=75, batch_size=8, lr=3e-3, seed=0, progress=False))
    with torch.no_grad():
        reconstruction = model(frames)
    rec_err = float(((reconstruction - frames) ** 2).sum(-1).sum(-1).mean())
    mean_err = float(((frames.mean(0) - frames) ** 2).sum(-1).sum(-1).mean())
    assert rec_err < 0.2 * mean_err, (rec_err, mean_err)


def test_configs_compose_with_the_thesis_latent_sizes_and_paper_training():
    from meshae.run.config import compose_config
    from meshae.run.steps import model_kwargs, train_settings, to_plain

    coma = compose_config(["dataset=gallop", "model=coma"])
    assert coma.model.latent_dim == 100  # Table 8.1
    assert model_kwargs(coma) == {"channels": [16, 16, 16, 32], "K": 6, "downsampling_factors": [4.0] * 4,
                                  "backend": "sparse", "loss": "l1"}  # the papers' L1
    settings = train_settings(to_plain(coma))
    # the paper's 8e-3 x 0.99 per epoch measured worse here; batch 4, not 16, for 34 frames (conf/model/coma.yaml)
    assert (settings.lr, settings.weight_decay, settings.epochs, settings.batch_size) == (1e-3, 0.0, 300, 4)
    assert settings.lr_decay == 1.0
    neural = compose_config(["dataset=gallop", "model=neural3dmm"])
    assert neural.model.latent_dim == 1024
    settings = train_settings(to_plain(neural))  # the authors' schedule, batch 4 (conf/model/neural3dmm.yaml)
    assert (settings.lr, settings.weight_decay, settings.epochs, settings.batch_size) == (1e-3, 5e-5, 300, 4)
    assert (settings.lr_decay, settings.lr_decay_every) == (0.99, 1)
    model = build_model("neural3dmm", 153, neural.model.latent_dim, **{**model_kwargs(neural),
                                                                       "downsampling_factors": SYN_FACTORS})
    assert isinstance(model, Neural3DMM) and model.spiral_rings == [2, 2, 1, 1] and model.dilation == [2, 2, 1, 1]
    assert model.loss_kind == "l1"
    assert isinstance(build_model("coma", 153, 10, **model_kwargs(coma)), CoMA)
