"""The reconstruction experiment of §8.2: fit on the training split, reconstruct the test split,
report RecErr (eq. (8.1)) per shape and its summary statistics.

Steps, each a plain function the run layer calls:

1. :func:`normalize_sequences` — map the meshes into [-1, 1] keeping the aspect ratio (§8.2:
   "For uniform results, I normalize all meshes into the range [-1, 1]"), one transform per
   sequence (the GALLOP convention of a global min/max) or per shape. Models are trained and
   evaluated in these coordinates, so RecErr is measured on the normalized meshes.
2. :func:`fit_models` — one model per connectivity for ``per_connectivity`` models (the thesis's
   baselines, §8.1), through the shared loop :func:`meshae.training.train_model`.
3. :func:`reconstruct` / :func:`per_shape_errors` — ``V_rec = de(en(V))`` for every test frame and
   ``RecErr = sum_v ||v - v_rec||^2`` per shape; optionally the components of one shape
   (BEAMS: one frame of every component of the same simulation and time step) are summed.
4. :func:`summarize` — mean, standard deviation, median and count per reported group
   (the whole dataset, or each sequence: GALLOP's horse / camel / elephant columns).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Callable, Iterable, Mapping, Sequence

import numpy as np
import pandas as pd
import torch

from meshae.datasets.contract import MeshSequence
from meshae.geometry.metrics import reconstruction_error
from meshae.geometry.normalize import normalize_to_unit_cube
from meshae.models.base import MeshAutoencoder
from meshae.training.loop import EpochCallback, TrainSettings, resolve_device, train_model

__all__ = [
    "NORMALIZATION_MODES",
    "normalize_sequences",
    "fit_models",
    "reconstruct",
    "per_shape_errors",
    "summarize",
]

NORMALIZATION_MODES = ("sequence", "shape", "none")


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


def _check_split(sequence: MeshSequence, split: str) -> np.ndarray:
    frames = sequence.frames(split)
    if frames.shape[0] == 0:
        raise ValueError(f"sequence {sequence.name!r} has no {split!r} frames")
    return frames


def fit_models(
    sequences: Sequence[MeshSequence],
    build: Callable[[MeshSequence], MeshAutoencoder],
    settings: TrainSettings,
    checkpoint_dir: str | Path | None = None,
    fingerprint: str = "",
    callbacks_for: Callable[[str], Iterable[EpochCallback]] | None = None,
) -> tuple[dict[str, MeshAutoencoder], dict[str, list[dict[str, float]]]]:
    """Train one model per sequence (= per connectivity) on its training frames.

    Args:
        build: makes the untrained model for a sequence (the run layer passes the config's model).
        checkpoint_dir: resumable checkpoints ``<dir>/<sequence>.pt`` (None = none).
        fingerprint: identifies the configuration; a checkpoint of another one is not resumed.
        callbacks_for: per-sequence epoch callbacks (e.g. metric loggers with a name prefix).

    Returns:
        ``{sequence name: trained model}`` and ``{sequence name: per-epoch history}``.
    """
    models, histories = {}, {}
    for sequence in sequences:
        model = build(sequence)
        if not model.per_connectivity:
            raise NotImplementedError(
                f"{type(model).__name__} handles several connectivities at once; fit it on all sequences "
                "together instead of through fit_models"
            )
        checkpoint = None if checkpoint_dir is None else Path(checkpoint_dir) / f"{sequence.name}.pt"
        result = train_model(
            model, _check_split(sequence, "train"), settings, checkpoint_path=checkpoint,
            fingerprint=f"{fingerprint}:{sequence.name}",
            callbacks=list(callbacks_for(sequence.name)) if callbacks_for else (),
            description=f"{type(model).__name__}[{sequence.name}]",
        )
        models[sequence.name] = model
        histories[sequence.name] = result.history
    return models, histories


@torch.no_grad()
def reconstruct(model: MeshAutoencoder, vertices: np.ndarray, batch_size: int = 64, device: str = "auto") -> np.ndarray:
    """``de(en(V))`` for frames ``(T, n, 3)``, batched, as float64 numpy."""
    target = resolve_device(device)
    model.to(target).eval()
    outputs = []
    for start in range(0, vertices.shape[0], batch_size):
        batch = torch.as_tensor(np.asarray(vertices[start : start + batch_size]), dtype=torch.float32, device=target)
        outputs.append(model(batch).double().cpu().numpy())
    if not outputs:
        return np.zeros((0, *vertices.shape[1:]))
    return np.concatenate(outputs)


def per_shape_errors(
    models: Mapping[str, MeshAutoencoder],
    sequences: Sequence[MeshSequence],
    split: str = "test",
    shape_key: Sequence[str] | None = None,
    device: str = "auto",
) -> pd.DataFrame:
    """RecErr, eq. (8.1), of every ``split`` frame of every sequence, one row per shape.

    Columns: ``sequence, frame, frame_label, n_vertices, rec_err`` and the sequences' per-frame
    attributes. With ``shape_key`` (attribute names, e.g. ``["simulation", "timestep"]``) the
    frames of different sequences that share those attribute values form one shape: their
    errors are summed (the sum of eq. (8.1) runs over all of the shape's vertices).
    """
    missing = [s.name for s in sequences if s.name not in models]
    if missing:
        raise ValueError(f"no trained model for sequences {missing}; have {sorted(models)}")
    rows = []
    for sequence in sequences:
        indices = sequence.indices(split)
        if indices.size == 0:
            continue
        truth = sequence.vertices[indices].astype(np.float64)
        errors = reconstruction_error(truth, reconstruct(models[sequence.name], truth, device=device))
        frame = {
            "sequence": sequence.name,
            "frame": indices,
            "frame_label": [sequence.frame_labels[i] for i in indices],
            "n_vertices": sequence.n_vertices,
            "rec_err": errors,
        }
        for key, values in sequence.attributes.items():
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
            rec_err=("rec_err", "sum"), n_vertices=("n_vertices", "sum"),
            n_components=("sequence", "nunique"), sequence=("sequence", lambda s: "+".join(sorted(set(s)))),
        ).reset_index()
    return table


def summarize(per_shape: pd.DataFrame, by: str | None = None, dataset: str = "dataset") -> dict[str, dict[str, float]]:
    """``{group: {mean, std, median, n_shapes}}`` of the per-shape RecErr.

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
    return summary
