"""CoSMA (meshae.models.cosma): Table 5.1's architectures, the surface-aware loss, rotation
augmentation, training through the shared loop and the collection path end to end."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import trimesh

from meshae.models import ConnectivityInfo, SpatialCoSMA, SpectralCoSMA, build_model
from meshae.models.cosma import AugmentedBatch
from meshae.models.patch_pca import PatchTables
from meshae.patches import extract_patches
from meshae.remesh.subdivide import subdivide
from meshae.training import TrainSettings, train_model

TABLE_5_1 = {
    "cosma_spatial": {"encoder.conv1": 912, "encoder.conv2": 3584, "encoder.fc": 8010, "decoder.fc": 8800,
                      "decoder.conv1": 3584, "decoder.conv2": 4864, "decoder.conv3": 336},
    "cosma_spectral": {"encoder.conv1": 304, "encoder.conv2": 3104, "encoder.fc": 4810, "decoder.fc": 5280,
                       "decoder.conv1": 6176, "decoder.conv2": 3088, "decoder.conv3": 291},
}
TOTALS = {"cosma_spatial": 30_090, "cosma_spectral": 23_053}
MODELS = list(TOTALS)


pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _frames(vertices: np.ndarray, count: int, seed: int = 0) -> torch.Tensor:
    """Smooth deformations of a shape: random bends and stretches."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        a, b, c = rng.uniform(-0.3, 0.3, size=3)
        x, y, z = vertices.T
        out.append(np.stack([x * (1 + a * z), y + b * np.sin(2 * x), z * (1 + c) + 0.2 * a * x * y], axis=1))
    return torch.as_tensor(np.stack(out), dtype=torch.float32)


@pytest.fixture(scope="module")
def sphere():
    base = trimesh.creation.icosahedron()
    sr = subdivide(base.vertices, base.faces, 4)
    info = ConnectivityInfo("ico", sr.faces, sr.vertices.astype(np.float32), sr.patch_vertices, 4)
    return sr, info, _frames(sr.vertices, 12)


def _model(name, info, **params):
    torch.manual_seed(0)
    model = build_model(name, None, 10, **params)
    model.add_connectivity(info)
    return model


@pytest.mark.parametrize("name", MODELS)
def test_parameter_counts_of_table_5_1(name):
    model = build_model(name, None, 10)
    assert sum(p.numel() for p in model.parameters()) == TOTALS[name]
    per_layer = {}
    for parameter_name, parameter in model.named_parameters():
        layer = ".".join(parameter_name.split(".")[:2])
        per_layer[layer] = per_layer.get(layer, 0) + parameter.numel()
    assert per_layer == TABLE_5_1[name]


def test_spatial_cosma_at_level_3_is_the_authors_network():
    """Fraunhofer-SCAI/conv_sr_mesh_autoencoder is written for rl = 3: its FC layers read the
    level-1 patch (6 vertices) in a 3x3 hexagdly array, 32 x 9 = 288 inputs -> 19,338 parameters."""
    model = build_model("cosma_spatial", None, 10, level=3)
    assert model.code_array == (3, 3)
    assert sum(p.numel() for p in model.parameters()) == 912 + 3584 + 2890 + 3168 + 3584 + 4864 + 336 == 19_338


@pytest.mark.parametrize("name", MODELS)
def test_layer_output_shapes_follow_table_5_1(name, sphere):
    _, info, frames = sphere
    model = _model(name, info)
    shapes = {}

    def recorder(label):
        def hook(module, inputs, output):
            shapes.setdefault(label, tuple(output.shape[1:]))
        return hook

    for layer in ("conv1", "pool1", "conv2", "pool2", "fc"):
        model.encoder[layer].register_forward_hook(recorder(f"en.{layer}"))
    for layer in ("fc", "unpool1", "conv1", "unpool2", "conv2", "conv3"):
        model.decoder[layer].register_forward_hook(recorder(f"de.{layer}"))
    with torch.no_grad():
        model(frames[:2], "ico")
    # the 267 padded vertices sit in the 276-node triangle (9 corner nodes repeat padded ones)
    expected = {"en.conv1": (16, 276), "en.pool1": (16, 78), "en.conv2": (32, 78), "en.pool2": (32, 15), "en.fc": (10,),
                "de.unpool1": (32, 78), "de.conv1": (16 if name == "cosma_spatial" else 32, 78),
                "de.unpool2": (16 if name == "cosma_spatial" else 32, 276), "de.conv2": (16, 276), "de.conv3": (3, 276)}
    expected["de.fc"] = (800,) if name == "cosma_spatial" else (480,)  # 32 x 5 x 5 hexagdly array / 32 x 15
    assert shapes == expected
    assert model.hierarchy.grids[0].n_padded == 267


@pytest.mark.parametrize("name", MODELS)
def test_forward_backward_embedding_and_translation_equivariance(name, sphere):
    sr, info, frames = sphere
    model = _model(name, info)
    out = model(frames[:3], "ico")
    assert out.shape == frames[:3].shape and torch.isfinite(out).all()
    assert model.embed(frames[:3], "ico").shape == (3, sr.n_base_faces * 10)  # hr = hr_p x #patches
    loss = model.training_loss(frames[:4], "ico")
    loss.backward()
    grads = {n: p.grad for n, p in model.named_parameters()}
    assert all(g is not None and torch.isfinite(g).all() for g in grads.values())
    assert sum(float(g.norm() > 0) for g in grads.values()) == len(grads)
    # patches are centred and the padding is affine: a translated shape is reconstructed translated
    with torch.no_grad():
        shift = torch.tensor([0.3, -0.2, 0.5])
        torch.testing.assert_close(model(frames[:2] + shift, "ico"), model(frames[:2], "ico") + shift, atol=2e-5, rtol=0)


def test_surface_aware_loss_over_patches_equals_the_full_mesh_mse(sphere):
    """Eqs. (5.10)-(5.12): with weights 1/|P_i|, the patch-wise loss summed over a mesh's patches is
    the sum of the squared errors over its vertices — every vertex counts once."""
    sr, info, frames = sphere
    model = _model("cosma_spectral", info)
    truth = frames[:3]
    reconstruction = truth + 0.05 * torch.randn_like(truth)
    table = torch.as_tensor(sr.patch_vertices)
    weights = model._context("ico", truth.device).surface_weight
    patch_loss = model.patch_loss(extract_patches(reconstruction, table), extract_patches(truth, table), weights)
    n_patches, m = table.shape
    mesh_mse = model.loss(truth, reconstruction, "ico")  # mean over vertices of |v - v'|^2
    torch.testing.assert_close(patch_loss * n_patches * m / sr.n_vertices, mesh_mse)
    # the plain patch MSE counts shared vertices (patch boundaries) several times
    plain = model.patch_loss(extract_patches(reconstruction, table), extract_patches(truth, table), None)
    assert not torch.isclose(plain * n_patches * m / sr.n_vertices, mesh_mse)
    assert float(weights.min()) == pytest.approx(1 / 5)  # a base vertex of degree 5 is in five patches


@pytest.mark.parametrize("name", MODELS)
def test_rotation_augmentation_is_a_consistent_regridding(name, sphere, monkeypatch):
    sr, info, frames = sphere
    model = _model(name, info)
    grid = model.hierarchy.grids[0]
    rotated = ConnectivityInfo("rot", sr.faces, info.template, sr.patch_vertices[:, grid.patch_rotation(1)], 4)
    model.add_connectivity(rotated)
    batch = frames[:2]
    ones = torch.ones(2, sr.n_base_faces, dtype=torch.long)
    # rotating every patch by 120 degrees = the connectivity whose patch grids start at the next corner
    inputs, centres = model.normalize(batch, "ico", rotations=ones)
    inputs_rot, centres_rot = model.normalize(batch, "rot")
    torch.testing.assert_close(inputs, inputs_rot)
    torch.testing.assert_close(centres, centres_rot)
    monkeypatch.setattr(model, "augment", lambda vertices, key=None: AugmentedBatch(vertices, ones))
    augmented = model.training_loss(batch, "ico")
    model.rotation_augment = False
    monkeypatch.undo()
    torch.testing.assert_close(augmented, model.training_loss(batch, "rot"))
    # the draw uses torch's global RNG (restored by training checkpoints)
    model.rotation_augment = True
    torch.manual_seed(3)
    first = model.augment(batch, "ico").rotations
    torch.manual_seed(3)
    assert torch.equal(first, model.augment(batch, "ico").rotations) and set(first.unique().tolist()) == {0, 1, 2}
    model.rotation_augment = False
    assert model.augment(batch, "ico").rotations is None


@pytest.mark.parametrize("name", MODELS)
def test_a_few_epochs_of_the_shared_training_loop_lower_the_loss(name):
    sr, info = _octahedron_info()
    model = _model(name, info)
    settings = TrainSettings(epochs=6, batch_size=4, lr=3e-3, seed=0, device="cpu", checkpoint_every=0, progress=False)
    history = train_model(model, {"octa": _frames(sr.vertices, 8)}, settings).history
    assert history[-1]["train_loss"] < 0.7 * history[0]["train_loss"], [h["train_loss"] for h in history]


def _octahedron_info():
    octahedron = trimesh.Trimesh(np.eye(3).tolist() + (-np.eye(3)).tolist(),
                                 [[0, 1, 2], [1, 3, 2], [3, 4, 2], [4, 0, 2], [1, 0, 5], [3, 1, 5], [4, 3, 5], [0, 4, 5]])
    sr = subdivide(octahedron.vertices, octahedron.faces, 4)  # 8 patches, corners of degree 4
    return sr, ConnectivityInfo("octa", sr.faces, sr.vertices.astype(np.float32), sr.patch_vertices, 4)


def test_resumed_training_with_rotation_augmentation_equals_an_uninterrupted_run(tmp_path):
    """The rotations come from torch's global RNG, which the checkpoint restores."""
    sr, info = _octahedron_info()
    frames = {"octa": _frames(sr.vertices, 6)}
    settings = TrainSettings(epochs=3, batch_size=3, seed=2, device="cpu", checkpoint_every=1, progress=False)

    class StopAfter:
        def __call__(self, epoch, metrics):
            if epoch == 2:
                raise KeyboardInterrupt

    reference = _model("cosma_spatial", info)
    full = train_model(reference, frames, settings)
    with pytest.raises(KeyboardInterrupt):
        train_model(_model("cosma_spatial", info), frames, settings, checkpoint_path=tmp_path / "c.pt", callbacks=[StopAfter()])
    resumed_model = _model("cosma_spatial", info)
    resumed = train_model(resumed_model, frames, settings, checkpoint_path=tmp_path / "c.pt")
    assert resumed.resumed_from_epoch == 1  # the callback of epoch 2 runs before its checkpoint
    for (name, a), (_, b) in zip(reference.state_dict().items(), resumed_model.state_dict().items()):
        if torch.is_tensor(a):
            torch.testing.assert_close(a, b, rtol=0, atol=0, msg=name)
    assert [h["train_loss"] for h in resumed.history] == [h["train_loss"] for h in full.history]


def test_model_configs_compose_and_build_the_thesis_models():
    from meshae.run.config import compose_config
    from meshae.run.steps import model_kwargs

    for name, cls in (("cosma_spatial", SpatialCoSMA), ("cosma_spectral", SpectralCoSMA)):
        cfg = compose_config(["dataset=beams", f"model={name}"])
        model = build_model(cfg.model.arch, None, cfg.model.latent_dim, **model_kwargs(cfg))
        assert isinstance(model, cls) and cfg.model.latent_dim == 10
        assert sum(p.numel() for p in model.parameters()) == TOTALS[name]


# Fig. 8.11's ablations: (the one setting that differs from the full model, learnable parameters).
# Spectral, channels 8/16: convolutions K·C_in·C_out + C_out = 152 + 784, FC 2,410 + 2,640, decoder
# convolutions 1,552 + 776 + 147 = 8,461; K = 4 scales every convolution weight by 4/6 (18,765).
ABLATIONS = {
    "cosma_spatial_no_sa": ({"surface_aware": False}, 30_090), "cosma_spectral_no_sa": ({"surface_aware": False}, 23_053),
    "cosma_spectral_k4": ({"K": 4}, 18_765),
    "cosma_spatial_c8": ({"channels": [8, 16]}, 12_042), "cosma_spectral_c8": ({"channels": [8, 16]}, 8_461),
    "cosma_spatial_hr8": ({"latent_dim": 8}, 26_888), "cosma_spectral_hr8": ({"latent_dim": 8}, 21_131),
}


@pytest.mark.parametrize("name", sorted(ABLATIONS))
def test_ablation_configs_of_fig_8_11_change_one_setting_of_the_full_model(name):
    from meshae.run.config import compose_config, to_plain
    from meshae.run.steps import model_kwargs

    changed, parameters = ABLATIONS[name]
    base = "cosma_spatial" if "spatial" in name else "cosma_spectral"
    ablated, full = (to_plain(compose_config(["experiment=fig_8_11", f"model={m}"]), ["model"])["model"] for m in (name, base))
    assert {key for key in full if ablated[key] != full[key]} == {"name", *changed}
    assert all(ablated[key] == value for key, value in changed.items())
    cfg = compose_config(["experiment=fig_8_11", f"model={name}"])
    model = build_model(cfg.model.arch, None, cfg.model.latent_dim, **model_kwargs(cfg))
    assert sum(p.numel() for p in model.parameters()) == parameters


def test_unknown_backend_and_level_are_rejected():
    with pytest.raises(ValueError, match="backend"):
        build_model("cosma_spatial", None, 10, hex_backend="nope")
    with pytest.raises(ValueError, match="at least 2"):
        build_model("cosma_spectral", None, 10, level=1)


# ------------------------------------------------------------------ the collection path, end to end


@pytest.fixture(scope="module")
def beams_members():
    """Two BEAMS components of different connectivity (with shape boundaries), remeshed to level 4
    with the `tiny` pipeline in-process (a few seconds), as the run layer's members."""
    from meshae.datasets.registry import load_dataset
    from meshae.remesh.collection import semiregular_sequence
    from meshae.remesh.pipeline import remesh_mesh
    from meshae.run.remesh_jobs import remesh_config
    from meshae.studies.reconstruction import collection_members, normalize_sequences

    sequences = normalize_sequences(load_dataset("beams", n_simulations=4, n_timesteps=6,
                                                 components=["rail_left", "crash_box_left"]))
    config = remesh_config("tiny")
    config["coarsen"]["target_faces"] = 16
    semiregular = {s.name: semiregular_sequence(s, remesh_mesh(s.vertices[0], s.faces, config, use_cache=False))
                   for s in sequences}
    return collection_members(sequences, semiregular)


def test_spectral_cosma_trains_on_a_remeshed_collection_and_reloads_without_its_data(beams_members, tmp_path):
    from meshae.studies.reconstruction import fit_models, per_shape_errors, reconstruct
    from meshae.training.bundle import load_model_bundle, save_model_bundle

    members = beams_members
    assert all(m.semiregular.hierarchy.level == 4 for m in members)
    settings = TrainSettings(epochs=1, batch_size=8, lr=1e-3, device="cpu", checkpoint_every=0, progress=False)
    models, histories = fit_models(members, lambda s: build_model("cosma_spectral", None, 10), settings)
    joint = models.joint
    assert set(joint.connectivities) == {"rail_left", "crash_box_left"} and len(histories["joint"]) == 1
    assert any(context.boundary.any() for context in joint._contexts.values())  # open surfaces: boundary padding
    errors = per_shape_errors(models, members)
    assert set(errors["sequence"]) == {"rail_left", "crash_box_left"} and np.isfinite(errors["rec_err"]).all()
    before = {m.name: reconstruct(joint, m.inputs("semiregular", "test")[:2], device="cpu", key=m.name) for m in members}
    save_model_bundle(tmp_path / "model.pt", models)
    loaded = load_model_bundle(tmp_path / "model.pt")  # the padding tables are rebuilt from the saved patch tables
    for member in members:
        again = reconstruct(loaded.joint, member.inputs("semiregular", "test")[:2], device="cpu", key=member.name)
        np.testing.assert_allclose(again, before[member.name], atol=1e-5)


def test_cosma_batches_count_patches_and_pass_once_per_rotation():
    """The authors' batches are 100 patches and their epoch holds three rotated copies of every
    patch: a frame of n patches gives round(100 / n) frames per batch, three passes per epoch."""
    from meshae.models.base import ConnectivityInfo, build_model
    from meshae.training.loop import epoch_batches

    model = build_model("cosma_spectral", None, 10, patches_per_batch=100)
    patches = np.arange(8 * 153).reshape(8, 153) % 400  # 8 patches of a level-4 grid
    model.build_context = lambda info: model._tables.__setitem__(info.key, PatchTables(info.patch_vertices, 400))
    model.add_connectivity(ConnectivityInfo("small", np.zeros((1, 3), dtype=np.int64), np.zeros((400, 3)),
                                            patch_vertices=patches, level=4))
    assert model.frames_per_batch("small", 16) == 12  # round(100 / 8)
    assert model.passes_per_epoch() == 3
    batches = epoch_batches({"small": 30}, {"small": 12}, seed=0, epoch=1, passes=3)
    assert sorted(len(b) for _, b in batches) == [6, 6, 6, 12, 12, 12, 12, 12, 12]
    counts = np.bincount(torch.cat([b for _, b in batches]).numpy(), minlength=30)
    assert (counts == 3).all()
    assert build_model("cosma_spectral", None, 10, rotation_augment=False).passes_per_epoch() == 1
    assert build_model("cosma_spatial", None, 10, patches_per_batch=None).frames_per_batch("any", 16) == 16


def test_reinitialization_keeps_the_layers_own_initialization():
    """Seeding re-draws the weights through the outermost ``reset_parameters`` only: the Xavier
    init with gain 0.2 of ChebConv's inner linear maps must survive (``model.modules()`` lists
    them after their ChebConv, and torch's default init would overwrite them)."""
    from meshae.nn.chebconv import ChebConv
    from meshae.training.loop import reinitialize_parameters

    model = build_model("cosma_spectral", None, 10)
    reset = reinitialize_parameters(model)
    assert not any(".lins." in name for name in reset)
    convs = [m for m in model.modules() if isinstance(m, ChebConv)]
    assert convs
    for conv in convs:
        for lin in conv.lins:
            fan_out, fan_in = lin.weight.shape
            bound = conv.gain * np.sqrt(6.0 / (fan_in + fan_out))
            largest = float(lin.weight.detach().abs().max())
            assert 0.5 * bound < largest <= bound + 1e-7


def test_auto_patch_scale_makes_training_patches_unit_rms_and_keeps_mesh_units(sphere):
    """patch_scale="auto" (ours): the centred unpadded training patches enter the network with RMS 1;
    normalize/denormalize still round-trip, and the loss is in the mesh's units whatever the scale."""
    sr, info, frames = sphere
    model = _model("cosma_spectral", info, patch_scale="auto")
    model.setup({"ico": frames})
    patches = extract_patches(frames, torch.as_tensor(sr.patch_vertices))
    rms = float(torch.sqrt(((patches - patches.mean(dim=2, keepdim=True)) ** 2).mean()))
    assert float(model.input_scale) == pytest.approx(1 / rms, rel=1e-5)
    inputs, state = model.normalize(frames[:2], "ico")
    assert float(torch.sqrt((inputs[:, :, model.patch_nodes] ** 2).mean())) == pytest.approx(1.0, rel=0.1)
    torch.testing.assert_close(model.denormalize(inputs[:, :, model.patch_nodes], state, "ico"), frames[:2], atol=1e-5, rtol=0)
    # a decoder that outputs zero: the loss is the mean weighted |patch|^2 in mesh units, scaled or not
    unscaled = _model("cosma_spectral", info, rotation_augment=False)
    scaled = _model("cosma_spectral", info, rotation_augment=False, patch_scale=40.0)
    for net in (unscaled, scaled):
        with torch.no_grad():
            for p in net.decoder.parameters():
                p.zero_()
    torch.testing.assert_close(scaled.training_loss(frames[:3], "ico"), unscaled.training_loss(frames[:3], "ico"))
    with pytest.raises(ValueError, match="patch_scale"):
        build_model("cosma_spectral", None, 10, patch_scale=0.0)


def test_a_model_saved_before_patch_scale_existed_loads_unscaled(sphere):
    _, info, frames = sphere
    model = _model("cosma_spectral", info, patch_scale=3.0)
    state = {k: v for k, v in model.state_dict().items() if k != "input_scale"}
    fresh = _model("cosma_spectral", info, patch_scale=3.0)
    fresh.load_state_dict(state)
    assert float(fresh.input_scale) == 1.0


def test_unit_rms_patches_reach_the_curved_part_of_elu_where_unscaled_ones_do_not(sphere):
    """The reason for patch_scale (README): on unscaled small patches ELU stays linear to first
    order. Scaled to unit RMS the pre-activations reach ELU's curved part at initialization already."""
    _, info, frames = sphere
    small = frames * 0.02  # patch sizes of a GALLOP animal at rl = 4 in its [-1, 1] frame
    fractions = {}
    for scale in (1.0, "auto"):
        model = _model("cosma_spectral", info, patch_scale=scale)
        model.setup({"ico": small})
        inputs, _ = model.normalize(small[:2], "ico")
        x = model.encoder["conv1"](inputs.reshape(-1, model.n_nodes, 3).transpose(1, 2))
        fractions[scale] = float((x < -0.1).float().mean())  # where ELU bends (ELU(-0.1) = -0.095)
    assert fractions[1.0] == 0.0 and fractions["auto"] > 0.05
