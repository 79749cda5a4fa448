"""The reconstruction experiment of §8.2: fit on the training split, reconstruct the test split,
report RecErr (eq. (8.1)) per shape and its summary statistics.

Steps, each a plain function the run layer calls:

1. :func:`normalize_sequences` — map the meshes into [-1, 1] keeping the aspect ratio (§8.2:
   "For uniform results, I normalize all meshes into the range [-1, 1]"), one transform per
   sequence (the GALLOP convention of a global min/max) or per shape. Models are trained and
   evaluated in these coordinates, so RecErr is measured on the normalized meshes.
2. :func:`collection_members` — each sequence (connectivity) with its SR remeshing, if any, and
   whether it is test-only (Table 8.6's unseen elephant).
3. :func:`fit_models` — one model per connectivity for ``per_connectivity`` models (the thesis's
   baselines, §8.1), one joint model for all connectivities otherwise (CoSMA, CCLB-AE, patch
   PCA), through the shared loop :func:`meshae.training.train_model`.
4. :func:`reconstruct_irregular` / :func:`per_shape_errors` — ``V_rec = de(en(V))`` for every
   test frame, carried back to the irregular mesh for SR models, and
   ``RecErr = sum_v ||v - v_rec||^2`` per shape on the irregular mesh; optionally the components
   of one shape (BEAMS: one frame of every component of the same simulation and time step) are summed.
5. :func:`summarize` — mean, standard deviation, median and count per reported group
   (the whole dataset, or each sequence: GALLOP's horse / camel / elephant columns).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable, Iterable, Mapping, Sequence

import numpy as np
import pandas as pd
import torch

from meshae.datasets.contract import MeshSequence
from meshae.geometry.metrics import reconstruction_error
from meshae.geometry.normalize import normalize_to_unit_cube
from meshae.models.base import INPUT_KINDS, ConnectivityInfo, MeshAutoencoder
from meshae.remesh.collection import SemiRegularSequence
from meshae.training.bundle import TrainedModels
from meshae.training.loop import EpochCallback, TrainSettings, resolve_device, train_model

__all__ = [
    "NORMALIZATION_MODES",
    "normalize_sequences",
    "CollectionMember",
    "collection_members",
    "as_members",
    "fit_models",
    "rec_err_callback",
    "rec_err_curve",
    "reconstruct",
    "reconstruct_irregular",
    "per_shape_errors",
    "summarize",
]

NORMALIZATION_MODES = ("sequence", "shape", "none")
log = logging.getLogger(__name__)


def normalize_sequences(
    sequences: Sequence[MeshSequence], mode: str = "sequence", method: str = "centered"
) -> list[MeshSequence]:
    """Copies of ``sequences`` with vertices in [-1, 1] (aspect ratio kept), §8.1–8.2.

    Args:
        mode: ``"sequence"``: one transform over all frames of a sequence (GALLOP's global
            min/max); ``"shape"``: every frame on its own; ``"none"``: unchanged.
        method: ``"centered"`` or ``"minmax"``, see
            :func:`meshae.geometry.normalize.normalize_to_unit_cube`.
    """
    if mode not in NORMALIZATION_MODES:
        raise ValueError(f"normalization mode must be one of {NORMALIZATION_MODES}, got {mode!r}")
    if mode == "none":
        return list(sequences)
    normalized = []
    for sequence in sequences:
        if mode == "sequence":
            vertices, _ = normalize_to_unit_cube(sequence.vertices, keep_aspect=True, method=method)
        else:
            vertices = np.stack(
                [normalize_to_unit_cube(frame, keep_aspect=True, method=method)[0] for frame in sequence.vertices]
            )
        normalized.append(replace(sequence, vertices=vertices.astype(np.float32),
                                  info={**sequence.info, "normalization": {"mode": mode, "method": method}}))
    return normalized


@dataclass(eq=False)
class CollectionMember:
    """One connectivity of a collection as the experiment sees it.

    Attributes:
        sequence: the irregular frames in the tables' frame (:func:`normalize_sequences`);
            RecErr is always measured on these (§8.2).
        semiregular: its SR remeshing (:mod:`meshae.remesh.collection`), for SR models.
        test_only: the connectivity is not trained on (Table 8.6's unseen elephant); all its
            frames of the test split are still evaluated.
    """

    sequence: MeshSequence
    semiregular: SemiRegularSequence | None = None
    test_only: bool = False

    @property
    def name(self) -> str:
        return self.sequence.name

    def _require(self, kind: str) -> None:
        if kind == "semiregular" and self.semiregular is None:
            raise ValueError(f"sequence {self.name!r} has no SR remeshing; prepare the SR collection (prepare_sr) first")
        if kind not in INPUT_KINDS:
            raise ValueError(f"input kind must be one of {INPUT_KINDS}, got {kind!r}")

    def inputs(self, kind: str, split: str | None = None, first: int | None = None) -> np.ndarray:
        """Model inputs ``(T', n_kind, 3)`` float32: the irregular frames or their SR frames
        (of one split, and only the ``first`` ones if given)."""
        self._require(kind)
        frames = self.sequence.frames(split)[:first]
        if kind == "irregular":
            return frames
        return self.semiregular.from_irregular(frames.astype(np.float64)).astype(np.float32)

    def to_irregular(self, values: np.ndarray, kind: str) -> np.ndarray:
        """Model outputs on the input mesh of ``kind`` carried to the irregular mesh."""
        self._require(kind)
        return values if kind == "irregular" else self.semiregular.to_irregular(values)

    def connectivity(self, kind: str) -> ConnectivityInfo:
        """What a model may know of this connectivity (its mesh, frame 0 as the template)."""
        self._require(kind)
        template = self.inputs(kind, first=1)[0]
        if kind == "irregular":
            return ConnectivityInfo(self.name, self.sequence.faces, template)
        hierarchy = self.semiregular.hierarchy
        return ConnectivityInfo(self.name, self.semiregular.sequence.faces, template,
                                patch_vertices=hierarchy.patch_vertices, level=hierarchy.level)


def collection_members(
    sequences: Sequence[MeshSequence],
    semiregular: Mapping[str, SemiRegularSequence] | None = None,
    test_only: Sequence[str] = (),
) -> list[CollectionMember]:
    """Members of a collection; ``test_only`` names sequences excluded from training."""
    names = {s.name for s in sequences}
    unknown = sorted(set(test_only) - names)
    if unknown:
        raise ValueError(f"test_only names sequences {unknown} that are not in the collection {sorted(names)}")
    semiregular = dict(semiregular or {})
    return [CollectionMember(s, semiregular.get(s.name), s.name in set(test_only)) for s in sequences]


def as_members(items: Sequence[CollectionMember | MeshSequence]) -> list[CollectionMember]:
    """Members as given; plain sequences become members without SR data (irregular models)."""
    return [item if isinstance(item, CollectionMember) else CollectionMember(item) for item in items]


def _check_split(member: CollectionMember, kind: str) -> np.ndarray:
    frames = member.inputs(kind, "train")
    if frames.shape[0] == 0:
        raise ValueError(f"sequence {member.name!r} has no 'train' frames")
    return frames


def fit_models(
    members: Sequence[CollectionMember | MeshSequence],
    build: Callable[[MeshSequence], MeshAutoencoder],
    settings: TrainSettings,
    checkpoint_dir: str | Path | None = None,
    fingerprint: str = "",
    callbacks_for: Callable[[str], Iterable[EpochCallback]] | None = None,
    test_every: int = 0,
    test_batch_size: int = 64,
) -> tuple[TrainedModels, dict[str, list[dict[str, float]]]]:
    """Train the model(s) of a collection on its training frames.

    A ``per_connectivity`` model (the baselines, §8.1) gets one instance per trained sequence:
    ``build(sequence)``. A joint model (CoSMA, CCLB-AE, patch PCA) is built once,
    learns every connectivity (test-only ones too, mesh only) through ``add_connectivity``
    and is trained on the training frames of all non-test-only sequences together.

    Args:
        checkpoint_dir: resumable checkpoints ``<dir>/<sequence>.pt`` (``<dir>/joint.pt``).
        fingerprint: identifies the configuration; a checkpoint of another one is not resumed.
        callbacks_for: epoch callbacks per trained unit (the sequence name, or ``"joint"``).
        test_every: every this many epochs (and after the last) the unit's test RecErr is added
            to its history (:func:`rec_err_callback`), before ``callbacks_for``'s callbacks
            run, so they log it too; 0: never. It reads the model only (no gradient, no RNG), so
            the trained weights are the same with or without it.
        test_batch_size: frames per forward pass of those evaluations.

    Returns:
        the trained models and ``{sequence name | "joint": per-epoch history}``.
    """
    members = as_members(members)
    trained = [m for m in members if not m.test_only]
    if not trained:
        raise ValueError("every sequence is test_only: nothing to train on")
    probe = build(trained[0].sequence)
    if probe.per_connectivity:
        if probe.input_kind == "semiregular":  # one model per SR connectivity (SubdivNet-AE): built for the SR mesh
            trained[0]._require("semiregular")
            probe = build(trained[0].semiregular.sequence)
        models, histories = {}, {}
        for member in trained:
            mesh = member.semiregular.sequence if probe.input_kind == "semiregular" else member.sequence
            model = probe if member is trained[0] else build(mesh)
            models[member.name], histories[member.name] = _train_one(
                model, member.name, {member.name: _check_split(member, model.input_kind)}, members=[member],
                settings=settings, checkpoint_dir=checkpoint_dir, fingerprint=fingerprint, callbacks_for=callbacks_for,
                test_every=test_every, test_batch_size=test_batch_size)
        return TrainedModels(per_sequence=models), histories
    frames = {m.name: _check_split(m, probe.input_kind) for m in trained}
    model, history = _train_one(probe, "joint", frames, members=members, settings=settings,
                                checkpoint_dir=checkpoint_dir, fingerprint=fingerprint, callbacks_for=callbacks_for,
                                test_every=test_every, test_batch_size=test_batch_size)
    return TrainedModels(joint=model), {"joint": history}


def _train_one(model, unit: str, frames, members, settings, checkpoint_dir, fingerprint, callbacks_for,
               test_every: int, test_batch_size: int):
    for member in members:
        model.add_connectivity(member.connectivity(model.input_kind))
    checkpoint = None if checkpoint_dir is None else Path(checkpoint_dir) / f"{unit}.pt"
    callbacks = [rec_err_callback(model, members, test_every, settings.epochs, settings.device, test_batch_size)
                 ] if test_every else []
    callbacks += list(callbacks_for(unit)) if callbacks_for else []
    result = train_model(
        model, frames if not model.per_connectivity else next(iter(frames.values())), settings,
        checkpoint_path=checkpoint, fingerprint=f"{fingerprint}:{unit}",
        callbacks=callbacks,
        description=f"{type(model).__name__}[{unit}]",
    )
    return model, result.history


def rec_err_callback(model: MeshAutoencoder, members: Sequence[CollectionMember], every: int, last_epoch: int,
                     device: str = "auto", batch_size: int = 64) -> EpochCallback:
    """An epoch callback adding the test error of ``model`` during training: after every
    ``every``-th epoch and after ``last_epoch``, ``test_rec_err`` (mean RecErr, eq. (8.1), over
    the test shapes of ``members``, as :func:`per_shape_errors` computes it for the evaluation)
    and, for several members, ``test_rec_err/<sequence>``. The test curve beside the loss curve
    shows how far a shortened run is from converged on the reported measure, not only on its
    training loss. The model is left in training mode."""
    if every < 1:
        raise ValueError(f"test_every must be >= 1 for a test-error callback, got {every}")
    models = TrainedModels(joint=model) if not model.per_connectivity else TrainedModels(
        per_sequence={member.name: model for member in members})

    def add_test_error(epoch: int, metrics: dict[str, float]) -> None:
        if epoch % every and epoch != last_epoch:
            return
        per_shape = per_shape_errors(models, members, device=device, batch_size=batch_size)
        model.train()
        metrics["test_rec_err"] = float(per_shape["rec_err"].mean())
        if per_shape["sequence"].nunique() > 1:
            for sequence, errors in per_shape.groupby("sequence", sort=False)["rec_err"]:
                metrics[f"test_rec_err/{sequence}"] = float(errors.mean())
        log.info("epoch %d: test RecErr %s", epoch, ", ".join(
            f"{key.removeprefix('test_rec_err').lstrip('/') or 'all'} {value:.4g}"
            for key, value in metrics.items() if key.startswith("test_rec_err")))

    return add_test_error


def rec_err_curve(history: Sequence[Mapping[str, float]]) -> dict[str, list]:
    """The test-error points of a training history, ``{"epoch": [...], "test_rec_err": [...],
    "test_rec_err/<sequence>": [...]}`` (empty when none was measured)."""
    rows = [(epoch, row) for epoch, row in enumerate(history, start=1) if "test_rec_err" in row]
    if not rows:
        return {}
    keys = sorted({key for _, row in rows for key in row if key.startswith("test_rec_err")})
    return {"epoch": [epoch for epoch, _ in rows], **{key: [row.get(key) for _, row in rows] for key in keys}}


@torch.no_grad()
def reconstruct(model: MeshAutoencoder, vertices: np.ndarray, batch_size: int = 64, device: str = "auto",
                key: str | None = None, embeddings: list | None = None) -> np.ndarray:
    """``de(en(V))`` for frames ``(T, n, 3)`` of connectivity ``key``, batched, as float64 numpy;
    the hidden representations ``en(V)`` are appended to ``embeddings`` when a list is given."""
    target = resolve_device(device)
    model.to(target).eval()
    outputs = []
    for start in range(0, vertices.shape[0], batch_size):
        batch = torch.as_tensor(np.asarray(vertices[start : start + batch_size]), dtype=torch.float32, device=target)
        reconstruction, latent = model.autoencode(batch, key)
        outputs.append(reconstruction.double().cpu().numpy())
        if embeddings is not None:
            embeddings.append(latent.double().cpu().numpy())
    if not outputs:
        return np.zeros((0, *vertices.shape[1:]))
    return np.concatenate(outputs)


def reconstruct_irregular(model: MeshAutoencoder, member: CollectionMember, split: str = "test",
                          batch_size: int = 64, device: str = "auto", embeddings: list | None = None) -> np.ndarray:
    """Reconstructions of a member's ``split`` frames on its *irregular* mesh (§8.2): SR models
    reconstruct the SR frames and the result is carried back with the SR→IR parametrization.
    A joint model learns a connectivity it does not know yet (mesh only) first."""
    _, outputs = reconstruct_model_mesh(model, member, split, batch_size, device, embeddings)
    return member.to_irregular(outputs, model.input_kind)


def reconstruct_model_mesh(model: MeshAutoencoder, member: CollectionMember, split: str = "test",
                           batch_size: int = 64, device: str = "auto",
                           embeddings: list | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(inputs, reconstructions)`` of a member's ``split`` frames on the mesh the model sees
    (the SR mesh for SR models), before anything is carried to the irregular mesh."""
    kind = model.input_kind
    if not model.per_connectivity and member.name not in model.connectivities:
        model.add_connectivity(member.connectivity(kind))
    inputs = member.inputs(kind, split)
    outputs = reconstruct(model, inputs, batch_size=batch_size, device=device, key=member.name, embeddings=embeddings)
    return inputs, outputs


def per_shape_errors(
    models: TrainedModels | Mapping[str, MeshAutoencoder],
    members: Sequence[CollectionMember | MeshSequence],
    split: str = "test",
    shape_key: Sequence[str] | None = None,
    device: str = "auto",
    batch_size: int = 64,
    embeddings: dict[str, np.ndarray] | None = None,
) -> pd.DataFrame:
    """RecErr, eq. (8.1), of every ``split`` frame of every member on its irregular mesh, one row per shape.

    Columns: ``sequence, connectivity, model_input, test_only, frame, frame_label, n_vertices
    (irregular), n_model_vertices, rec_err, model_mse`` and the sequences' per-frame attributes
    (``model_mse``: the mean over the model's own vertices — the SR mesh for SR models — of
    ``|v - v_rec|²`` against the model's input frame, the "Mean Squared Error" the CoSMA authors'
    test script logs; for an irregular-mesh model ``rec_err / n_vertices``; with a ``shape_key``
    the mean over the shape's components). With
    ``shape_key`` (attribute names, e.g. ``["simulation", "timestep"]``) the frames of different
    sequences that share those attribute values form one shape: their errors are summed (the
    sum of eq. (8.1) runs over all of the shape's vertices).

    ``embeddings``, when a dict is given, receives the hidden representation of every evaluated
    frame, ``{sequence: (T', hr)}`` (for a patch model the concatenated patch codes, §5.2.4),
    from the same forward pass.
    """
    if not isinstance(models, TrainedModels):
        models = TrainedModels(per_sequence=dict(models))
    rows = []
    for member in as_members(members):
        indices = member.sequence.indices(split)
        if indices.size == 0:
            continue
        if models.joint is None and member.test_only and member.name not in models.per_sequence:
            continue  # a per-connectivity model cannot reconstruct a connectivity it never saw
        model = models.model_for(member.name)
        truth = member.sequence.vertices[indices].astype(np.float64)
        latents: list[np.ndarray] = []
        inputs, outputs = reconstruct_model_mesh(model, member, split, batch_size, device, latents)
        errors = reconstruction_error(truth, member.to_irregular(outputs, model.input_kind))
        # what the CoSMA authors' test script reports: mean over the model's (SR) vertices
        model_mse = ((outputs - inputs.astype(np.float64)) ** 2).sum(axis=-1).mean(axis=-1)
        if embeddings is not None:
            embeddings[member.name] = np.concatenate(latents)
        frame = {
            "sequence": member.name, "connectivity": f"{member.name} ({member.sequence.n_vertices} V)",
            "model_input": model.input_kind, "test_only": member.test_only,
            "frame": indices, "frame_label": [member.sequence.frame_labels[i] for i in indices],
            "n_vertices": member.sequence.n_vertices,
            "n_model_vertices": inputs.shape[1], "rec_err": errors, "model_mse": model_mse,
        }
        for key, values in member.sequence.attributes.items():
            frame[key] = [values[i] for i in indices]
        rows.append(pd.DataFrame(frame))
    if not rows:
        raise ValueError(f"no {split!r} frames in any sequence")
    table = pd.concat(rows, ignore_index=True)
    if shape_key:
        absent = [key for key in shape_key if key not in table.columns]
        if absent:
            raise ValueError(f"shape_key attributes {absent} are not attributes of the sequences")
        grouped = table.groupby(list(shape_key), sort=True)
        table = grouped.agg(
            rec_err=("rec_err", "sum"), n_vertices=("n_vertices", "sum"), model_mse=("model_mse", "mean"),
            n_components=("sequence", "nunique"), sequence=("sequence", lambda s: "+".join(sorted(set(s)))),
        ).reset_index()
    return table


def summarize(per_shape: pd.DataFrame, by: str | None = None, dataset: str = "dataset") -> dict[str, dict[str, float]]:
    """``{group: {mean, std, median, n_shapes}}`` of the per-shape RecErr (and the mean ``model_mse``
    where the table has that column, :func:`per_shape_errors`).

    ``by=None`` reports one group named ``dataset``; ``by="sequence"`` one per sequence.
    The std is the population standard deviation over shapes (the spread over seeds is the
    table's business).
    """
    groups = {dataset: per_shape} if by is None else dict(tuple(per_shape.groupby(by, sort=False)))
    summary = {}
    for name, frame in groups.items():
        values = frame["rec_err"].to_numpy(dtype=np.float64)
        summary[str(name)] = {
            "mean": float(values.mean()), "std": float(values.std()),
            "median": float(np.median(values)), "n_shapes": int(values.size),
        }
        if "model_mse" in frame:  # per shape: mean over the model's vertices (per_shape_errors)
            summary[str(name)]["model_mse"] = float(frame["model_mse"].to_numpy(dtype=np.float64).mean())
    return summary
