"""The collection spine: SR collections, joint models across connectivities, evaluation on the
irregular meshes, test-only sequences. Two BEAMS components of different connectivity, remeshed
with the `tiny` pipeline (a few seconds), stand in for a collection."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch

from meshae.datasets.contract import load_collection
from meshae.models import MeshAutoencoder, build_model
from meshae.models.base import register_model
from meshae.remesh.collection import load_sr_collection
from meshae.remesh.pipeline import remesh_mesh, save_remeshing
from meshae.run.remesh_jobs import remesh_config
from meshae.studies.reconstruction import (fit_models, normalize_sequences, per_shape_errors, reconstruct,
                                           rec_err_callback, rec_err_curve, reconstruct_irregular, summarize)
from meshae.training import TrainSettings, load_checkpoint, train_model
from meshae.training.bundle import load_model_bundle, save_model_bundle

from .test_training import _StopAfter, _weights

BIN = Path(sys.executable).parent
COMPONENTS = ["rail_left", "crash_box_left"]
DATASET = ["dataset=beams", "dataset.params.n_simulations=4", "dataset.params.n_timesteps=6",
           f"dataset.params.components=[{','.join(COMPONENTS)}]"]


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(BIN / args[0]), *args[1:]], capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    """A prepared two-component BEAMS collection and its SR collection, built by the console
    scripts; the remeshings (Table 7.1's job outputs) are made here with the `tiny` pipeline."""
    root = tmp_path_factory.mktemp("joint")
    prepared = _run("meshae-prepare", *DATASET, f"paths.results={root}")
    assert prepared.returncode == 0, prepared.stderr[-2000:]
    config = remesh_config("tiny")
    config["coarsen"]["target_faces"] = 16
    for sequence in load_collection(root / "prepare/beams"):
        result = remesh_mesh(sequence.vertices[0], sequence.faces, config, use_cache=False)
        save_remeshing(result, root / f"remesh/beams/{sequence.name}.npz")
    made = _run("meshae-prepare-sr", *DATASET, f"paths.results={root}")
    assert made.returncode == 0, made.stderr[-2000:]
    return root


def _members(results: Path, test_only=()):
    """The collection as the run layer loads it (dataset config's normalization, SR collection)."""
    from meshae.run.config import compose_config
    from meshae.run.steps import load_members

    cfg = compose_config([*DATASET, "model=patch_pca", f"paths.results={results}",
                          f"dataset.test_only=[{','.join(test_only)}]"])
    return load_members(cfg)


def test_sr_collection_holds_frames_hierarchy_and_both_maps(results):
    ir = {s.name: s for s in load_collection(results / "prepare/beams")}
    sr = load_sr_collection(results / "prepare_sr/beams")
    assert list(sr) == COMPONENTS
    for name, item in sr.items():
        assert item.hierarchy.level == 4 and item.hierarchy.patch_vertices.shape == (item.hierarchy.n_base_faces, 153)
        assert item.sequence.split == ir[name].split and item.sequence.n_frames == ir[name].n_frames
        assert item.n_ir_vertices == ir[name].n_vertices
        # stored SR frames are the transferred irregular frames; the maps work on any frame
        np.testing.assert_allclose(item.sequence.vertices, item.from_irregular(ir[name].vertices.astype(np.float64)), atol=1e-5)
        back = item.to_irregular(item.sequence.vertices.astype(np.float64))
        assert back.shape == ir[name].vertices.shape


def test_identity_round_trip_reproduces_the_table_7_1_error(results):
    """IR -> SR -> IR with the unchanged SR frames through the evaluation path = Table 7.1's error."""
    from meshae.remesh.pipeline import load_remeshing
    from meshae.studies.remeshing import normalized_frames, remeshing_errors

    @register_model("identity_sr_test")
    class IdentitySR(MeshAutoencoder):
        per_connectivity, input_kind = False, "semiregular"

        def encode(self, inputs, key=None):
            return inputs.reshape(inputs.shape[0], -1)

        def decode(self, latent, key=None):
            return latent.reshape(latent.shape[0], -1, 3)

    identity = build_model("identity_sr_test", None, 1)
    members = _members(results)
    errors = per_shape_errors({m.name: identity for m in members}, members, split="test")
    for member in members:
        raw = next(s for s in load_collection(results / "prepare/beams") if s.name == member.name)
        remeshing = load_remeshing(results / f"remesh/beams/{member.name}.npz")
        test = raw.indices("test")
        table_7_1 = remeshing_errors(normalized_frames(raw), raw.faces, remeshing.sr.faces, remeshing.parametrization,
                                     frames=test)
        ours = errors[errors["sequence"] == member.name]["rec_err"].to_numpy()
        np.testing.assert_allclose(ours, table_7_1.errors, rtol=1e-4, atol=1e-9)  # float32 path: ~1e-13 where the SR mesh is exact
        assert table_7_1.errors.mean() > 0  # the remeshing error is the floor of every SR model


def test_joint_model_trained_on_two_connectivities_through_the_console_scripts(results):
    common = ["model=patch_fc_ae", "train.epochs=3", "train.device=cpu", "train.batch_size=4", "train.test_every=2",
              *DATASET, f"paths.results={results}"]
    trained = _run("meshae-train", *common)
    assert trained.returncode == 0, trained.stderr[-3000:]
    evaluated = _run("meshae-evaluate", *common)
    assert evaluated.returncode == 0, evaluated.stderr[-3000:]
    (run_dir,) = (results / "train/beams/patch_fc_ae").iterdir()
    info = json.loads((run_dir / "run.json").read_text())
    models = load_model_bundle(run_dir / "model.pt")
    assert models.joint is not None and set(models.joint.connectivities) == set(COMPONENTS)
    assert info["parameters"] == sum(p.numel() for p in models.joint.parameters()) == models.n_parameters
    assert info["trained_on"] == COMPONENTS and list(info["final_train_loss"]) == ["joint"]
    # the run records the remeshings it learned on; evaluating it on another one is refused
    remeshings = {m.name: m.semiregular.sequence.info["remeshing"]["key"][:12] for m in _members(results)}
    assert info["remeshings"] == remeshings
    run_json = (run_dir / "run.json").read_text()
    (run_dir / "run.json").write_text(json.dumps({**info, "remeshings": {**remeshings, "rail_left": "0" * 12}}))
    try:
        refused = _run("meshae-evaluate", *common)
    finally:
        (run_dir / "run.json").write_text(run_json)
    assert refused.returncode != 0 and "rail_left: trained on 000000000000, now " + remeshings["rail_left"] in refused.stdout + refused.stderr
    per_shape = pd.read_csv(results / "evaluate/adhoc/beams/patch_fc_ae/seed0/per_shape.csv")
    assert set(per_shape["sequence"]) == set(COMPONENTS) and set(per_shape["model_input"]) == {"semiregular"}
    for member in _members(results):  # model_mse: the error on the SR mesh, before the carry to the irregular one
        inputs = member.inputs("semiregular", "test").astype(np.float64)
        on_sr = reconstruct(models.joint, inputs, device="cpu", key=member.name)
        np.testing.assert_allclose(per_shape.loc[per_shape["sequence"] == member.name, "model_mse"],
                                   ((on_sr - inputs) ** 2).sum(-1).mean(-1), rtol=1e-4)
    # the test curve of train.test_every ends where the evaluation step's RecErr is
    curve = info["test_rec_err_history"]["joint"]
    assert curve["epoch"] == [2, 3]
    assert curve["test_rec_err"][-1] == pytest.approx(per_shape["rec_err"].mean(), rel=1e-6)
    sizes = per_shape.groupby("sequence")["n_vertices"].first()
    assert sizes["rail_left"] != sizes["crash_box_left"]  # two connectivities, one model, irregular RecErr
    # the concatenated patch embeddings of every test frame: (frames, #patches x hr_p)
    with np.load(results / "evaluate/adhoc/beams/patch_fc_ae/seed0/embeddings.npz") as embeddings:
        for name in COMPONENTS:
            n_patches = models.joint.connectivities[name].patch_vertices.shape[0]
            assert embeddings[name].shape == ((per_shape["sequence"] == name).sum(), n_patches * 10)


def test_joint_resume_equals_an_uninterrupted_run(results, tmp_path):
    members = _members(results)
    frames = {m.name: m.inputs("semiregular", "train") for m in members}
    settings = TrainSettings(epochs=4, batch_size=4, seed=1, device="cpu", checkpoint_every=2, progress=False)

    def fresh():
        model = build_model("patch_fc_ae", None, 3, hidden=[16])
        for member in members:
            model.add_connectivity(member.connectivity("semiregular"))
        return model

    reference = fresh()
    full = train_model(reference, frames, settings)
    assert {"train_loss/rail_left", "train_loss/crash_box_left"} <= set(full.history[-1])
    with pytest.raises(KeyboardInterrupt):
        train_model(fresh(), frames, settings, checkpoint_path=tmp_path / "joint.pt", fingerprint="x",
                    callbacks=[_StopAfter(3)])
    assert load_checkpoint(tmp_path / "joint.pt")["epoch"] == 2
    resumed_model = fresh()
    resumed = train_model(resumed_model, frames, settings, checkpoint_path=tmp_path / "joint.pt", fingerprint="x")
    assert resumed.resumed_from_epoch == 2
    for key, value in _weights(reference).items():
        torch.testing.assert_close(_weights(resumed_model)[key], value, rtol=0, atol=0)
    assert [h["train_loss"] for h in resumed.history] == [h["train_loss"] for h in full.history]


def test_saved_joint_model_reconstructs_without_its_training_data(results, tmp_path):
    members = _members(results)
    models, _ = fit_models(members, lambda s: build_model("patch_pca", s.n_vertices, 4), TrainSettings(progress=False))
    before = {m.name: reconstruct_irregular(models.joint, m) for m in members}
    save_model_bundle(tmp_path / "model.pt", models)
    loaded = load_model_bundle(tmp_path / "model.pt")
    # the context (patch tables) came back with the bundle: no SR collection needed to rebuild it
    assert set(loaded.joint.connectivities) == set(before)
    for member in members:
        sr_frames = torch.as_tensor(member.inputs("semiregular", "test"))
        with torch.no_grad():
            again = member.to_irregular(loaded.joint(sr_frames, member.name).double().numpy(), "semiregular")
        np.testing.assert_allclose(again, before[member.name], atol=1e-6)


def test_test_only_sequence_is_reconstructed_by_the_joint_model_and_skipped_by_per_connectivity_ones(results):
    members = _members(results, test_only=["crash_box_left"])
    joint, histories = fit_models(members, lambda s: build_model("patch_pca", s.n_vertices, 4), TrainSettings(progress=False))
    assert list(histories) == ["joint"]
    # fitted on rail_left's patches only: crash_box_left is known by its mesh, never by its frames
    members_seen = _members(results)
    seen, _ = fit_models(members_seen, lambda s: build_model("patch_pca", s.n_vertices, 4), TrainSettings(progress=False))
    assert not torch.allclose(joint.joint.components, seen.joint.components)
    errors = per_shape_errors(joint, members)
    unseen = errors[errors["sequence"] == "crash_box_left"]
    assert len(unseen) > 0 and unseen["test_only"].all() and np.isfinite(unseen["rec_err"]).all()
    per_animal, _ = fit_models(members, lambda s: build_model("pca", s.n_vertices, 2), TrainSettings(progress=False))
    assert set(per_shape_errors(per_animal, members)["sequence"]) == {"rail_left"}
    with pytest.raises(ValueError, match="every sequence is test_only"):
        fit_models(_members(results, test_only=COMPONENTS), lambda s: build_model("patch_pca", None, 4), TrainSettings())


def test_test_error_curve_matches_the_evaluation_and_leaves_the_training_unchanged(results, tmp_path):
    members = _members(results)
    settings = TrainSettings(epochs=5, batch_size=4, seed=2, device="cpu", progress=False, checkpoint_every=2)

    def build(_sequence):
        return build_model("patch_fc_ae", None, 3, hidden=[16])

    plain, plain_histories = fit_models(members, build, settings)
    tested, histories = fit_models(members, build, settings, test_every=2, test_batch_size=3)
    for key, value in _weights(plain.joint).items():  # evaluating in between changes no weight
        torch.testing.assert_close(_weights(tested.joint)[key], value, rtol=0, atol=0)
    assert [h["train_loss"] for h in histories["joint"]] == [h["train_loss"] for h in plain_histories["joint"]]
    curve = rec_err_curve(histories["joint"])
    assert curve["epoch"] == [2, 4, 5]  # every 2nd epoch and the last
    assert set(curve) == {"epoch", "test_rec_err", "test_rec_err/rail_left", "test_rec_err/crash_box_left"}
    final = per_shape_errors(tested, members)  # what the evaluation step reports
    assert curve["test_rec_err"][-1] == pytest.approx(final["rec_err"].mean(), rel=1e-9)
    for name in COMPONENTS:
        assert curve[f"test_rec_err/{name}"][-1] == pytest.approx(
            final.loc[final["sequence"] == name, "rec_err"].mean(), rel=1e-9)
    assert curve["test_rec_err"][0] > curve["test_rec_err"][-1]  # it learns
    assert rec_err_curve(plain_histories["joint"]) == {}
    # the points survive an interruption: they are part of the checkpointed history
    with pytest.raises(KeyboardInterrupt):
        fit_models(members, build, settings, checkpoint_dir=tmp_path, fingerprint="f", test_every=2,
                   callbacks_for=lambda _unit: [_StopAfter(3)])
    _, resumed = fit_models(members, build, settings, checkpoint_dir=tmp_path, fingerprint="f", test_every=2)
    assert rec_err_curve(resumed["joint"])["test_rec_err"] == pytest.approx(curve["test_rec_err"], rel=1e-9)
    per_component, per_histories = fit_models(members, lambda s: build_model("fc_ae", s.n_vertices, 3, hidden=[16]),
                                              settings, test_every=5)
    errors = per_shape_errors(per_component, members)
    for name in COMPONENTS:  # a per-connectivity model is tested on its own sequence only
        assert rec_err_curve(per_histories[name]) == {
            "epoch": [5], "test_rec_err": [pytest.approx(errors.loc[errors["sequence"] == name, "rec_err"].mean(), rel=1e-9)]}
    with pytest.raises(ValueError, match="test_every must be >= 1"):
        rec_err_callback(tested.joint, members, 0, 5)


def test_fc_ae_learns_more_than_the_mean_training_shape():
    """End to end on a small SYN: the FC-AE's test RecErr is below that of predicting the mean
    training shape (the baseline every learned model must beat)."""
    from meshae.datasets.syn import make_syn

    sequences = normalize_sequences(make_syn(n_grid=10, test_fraction=0.2))
    models, _ = fit_models(sequences, lambda s: build_model("fc_ae", s.n_vertices, 4, hidden=[64]),
                           TrainSettings(epochs=150, batch_size=16, lr=2e-3, device="cpu", progress=False))
    learned = summarize(per_shape_errors(models, sequences))["dataset"]["mean"]
    syn = sequences[0]
    mean_shape = syn.frames("train").astype(np.float64).mean(axis=0)
    baseline = float(((syn.frames("test") - mean_shape) ** 2).sum(axis=(1, 2)).mean())
    assert learned < 0.5 * baseline, (learned, baseline)


def test_train_here_test_there_through_the_console_scripts(results):
    """A patch model trained on BEAMS components reconstructs SYN (a dataset it never saw):
    `evaluate.dataset` names the test dataset; its columns say where the model came from."""
    for step in ("meshae-prepare", "meshae-prepare-sr"):
        done = _run(step, "dataset=syn_tiny", f"paths.results={results}")
        assert done.returncode == 0, done.stderr[-2000:]
    common = ["model=patch_pca", "train.device=cpu", *DATASET, f"paths.results={results}", "tracking.enabled=false"]
    assert _run("meshae-train", *common).returncode == 0
    evaluated = _run("meshae-evaluate", *common, "evaluate.dataset=syn_tiny")
    assert evaluated.returncode == 0, evaluated.stderr[-3000:]
    out = results / "evaluate/adhoc/beams/patch_pca/seed0/on_syn_tiny"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["dataset"] == "beams" and summary["test_dataset"] == "syn_tiny"
    assert list(summary["groups"]) == ["syn_tiny_from_beams"] and summary["groups"]["syn_tiny_from_beams"]["n_shapes"] == 9
    per_shape = pd.read_csv(out / "per_shape.csv")
    assert set(per_shape["sequence"]) == {"syn"} and (per_shape["rec_err"] > 0).all()


def test_run_plan_of_an_out_of_distribution_table_names_both_sides():
    from meshae.run.config import run_plan

    plan = run_plan("table_8_7")
    cross = {(s.dataset, s.test_dataset, s.model, s.seed): s for s in plan if s.test_dataset}
    assert {key[:2] for key in cross} == {("gallop", "beams"), ("beams", "gallop")}
    own = {(s.dataset, s.model, s.seed): s for s in plan if not s.test_dataset}
    assert {key[2] for key in cross} == {key[1] for key in own} >= {"patch_pca", "cosma_spectral"}
    for (train, test, model, seed), spec in cross.items():
        assert spec.run_dir == own[(train, model, seed)].run_dir  # one training run, two evaluations
        assert spec.eval_dir.endswith(f"/on_{test}") and spec.prepared_sr.endswith(f"prepare_sr/{test}")
        assert spec.evaluate_hash != own[(train, model, seed)].evaluate_hash


def test_syn_is_one_valid_level_4_patch():
    from meshae.datasets.syn import make_syn, triangle_grid
    from meshae.remesh.collection import native_semiregular, patch_table_of_grid
    from meshae.remesh.subdivide import check_semiregular

    syn = make_syn(n_grid=3)[0]
    item = native_semiregular(syn, patch_table_of_grid(triangle_grid()[0], 4), 4)
    assert check_semiregular(item.hierarchy) == [] and item.hierarchy.patch_vertices.shape == (1, 153)
    np.testing.assert_array_equal(item.to_irregular(syn.vertices), syn.vertices)  # identity maps
