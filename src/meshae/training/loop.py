"""The training loop shared by all gradient-trained mesh autoencoders.

What it guarantees, whatever the model:

* **Determinism** — :func:`seed_everything` seeds Python, numpy and torch and asks torch for
  deterministic kernels; the batch order of epoch ``e`` comes from a generator seeded with
  ``(seed, e)``, so it does not depend on how many epochs ran in this process.
* **Checkpoints and resume** — every ``checkpoint_every`` epochs (and at the end) the model,
  the optimizer, torch's global RNG state (dropout) and the loss history are written
  atomically. Called again with the same checkpoint path and fingerprint, training continues
  after the last saved epoch and ends with the same weights as an uninterrupted run.
* **NaN guard** — a non-finite loss stops training at once with :class:`TrainingDivergedError`
  naming the epoch and the batch.
* **Devices** — ``device="auto"`` takes CUDA when available; ``"cuda"`` without a GPU fails.
* **Hooks** — no tracking library is imported here: callers pass callbacks
  (``on_epoch_end(epoch, metrics)``) that log wherever they like (the run layer logs to MLflow).

Closed-form models (``model.closed_form``, e.g. PCA) are fitted once by ``model.fit`` through
the same entry point, :func:`train_model`, so both kinds share one train/evaluate path.
"""

from __future__ import annotations

import logging
import math
import os
import random
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol, Sequence

import numpy as np
import torch
from tqdm.auto import tqdm

from meshae.models.base import MeshAutoencoder
from meshae.utils.atomic import atomic_path

__all__ = [
    "TrainSettings",
    "TrainResult",
    "TrainingDivergedError",
    "EpochCallback",
    "resolve_device",
    "seed_everything",
    "epoch_permutation",
    "train_model",
    "load_checkpoint",
]

log = logging.getLogger(__name__)
CHECKPOINT_FORMAT = 1


class TrainingDivergedError(RuntimeError):
    """The loss became NaN or infinite; the message names the epoch and the batch."""


class EpochCallback(Protocol):
    def __call__(self, epoch: int, metrics: dict[str, float]) -> None: ...


@dataclass
class TrainSettings:
    """Optimization settings (Adam, as every model of §8.1 uses).

    Attributes:
        epochs: number of passes over the training frames.
        batch_size: frames per step (the last batch of an epoch may be smaller).
        lr: Adam learning rate.
        weight_decay: Adam weight decay.
        seed: seeds initialization, batch order and dropout.
        device: ``"auto"``, ``"cpu"`` or ``"cuda"`` (also ``"cuda:1"``).
        checkpoint_every: write a resumable checkpoint every this many epochs (0 = only at the end).
        threads: torch intra-op threads (0 = leave torch's default).
        progress: show a tqdm progress bar over epochs.
    """

    epochs: int = 10
    batch_size: int = 16
    lr: float = 1e-3
    weight_decay: float = 0.0
    seed: int = 0
    device: str = "auto"
    checkpoint_every: int = 5
    threads: int = 0
    progress: bool = True

    def __post_init__(self) -> None:
        if self.epochs < 1:
            raise ValueError(f"train.epochs must be at least 1, got {self.epochs}")
        if self.batch_size < 1:
            raise ValueError(f"train.batch_size must be at least 1, got {self.batch_size}")
        if not self.lr > 0:
            raise ValueError(f"train.lr must be positive, got {self.lr}")
        if self.checkpoint_every < 0:
            raise ValueError(f"train.checkpoint_every must be >= 0, got {self.checkpoint_every}")


@dataclass
class TrainResult:
    """What a training call produced: the per-epoch history and where it started."""

    history: list[dict[str, float]] = field(default_factory=list)
    resumed_from_epoch: int = 0
    device: str = "cpu"

    @property
    def final_loss(self) -> float:
        return float(self.history[-1]["train_loss"]) if self.history else math.nan


def resolve_device(device: str) -> torch.device:
    """``"auto"`` → CUDA if available else CPU; an explicit ``"cuda"`` needs a GPU."""
    if device == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if device.startswith("cuda") and not torch.cuda.is_available():
        raise ValueError(f"train.device={device!r} but torch sees no CUDA device; use 'auto' or 'cpu'")
    if device != "cpu" and not device.startswith("cuda"):
        raise ValueError(f"train.device must be 'auto', 'cpu' or 'cuda[:i]', got {device!r}")
    return torch.device(device)


def seed_everything(seed: int) -> None:
    """Seed Python, numpy and torch (CPU and CUDA) and request deterministic kernels."""
    os.environ.setdefault("CUBLAS_WORKSPACE_CONFIG", ":4096:8")  # needed by deterministic cuBLAS
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)
    torch.use_deterministic_algorithms(True, warn_only=True)
    torch.backends.cudnn.benchmark = False


def epoch_permutation(n_frames: int, seed: int, epoch: int) -> torch.Tensor:
    """Batch order of one epoch, a function of ``(seed, epoch)`` only (resume-safe)."""
    generator = torch.Generator().manual_seed(seed * 1_000_003 + epoch)
    return torch.randperm(n_frames, generator=generator)


def _rng_state() -> dict[str, Any]:
    state: dict[str, Any] = {"torch": torch.get_rng_state()}
    if torch.cuda.is_available():
        state["cuda"] = torch.cuda.get_rng_state_all()
    return state


def _set_rng_state(state: dict[str, Any]) -> None:
    torch.set_rng_state(state["torch"])
    if "cuda" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["cuda"])


def _save_checkpoint(path: Path, payload: dict[str, Any]) -> None:
    with atomic_path(path) as tmp:
        torch.save(payload, tmp)


def load_checkpoint(path: str | Path, map_location: str | torch.device = "cpu") -> dict[str, Any]:
    """Read a checkpoint written by :func:`train_model` (tensors and plain containers only)."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: checkpoint not found")
    try:
        payload = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as err:  # torch raises several types for corrupt files
        raise ValueError(f"{path}: not a readable checkpoint ({err})") from None
    if not isinstance(payload, dict) or payload.get("format") != CHECKPOINT_FORMAT:
        raise ValueError(f"{path}: not a meshae training checkpoint (format {CHECKPOINT_FORMAT})")
    return payload


def _as_tensor(vertices: np.ndarray | torch.Tensor, device: torch.device) -> torch.Tensor:
    tensor = torch.as_tensor(np.asarray(vertices) if not torch.is_tensor(vertices) else vertices)
    return tensor.to(device=device, dtype=torch.float32)


def train_model(
    model: MeshAutoencoder,
    train_vertices: np.ndarray | torch.Tensor,
    settings: TrainSettings,
    checkpoint_path: str | Path | None = None,
    fingerprint: str = "",
    callbacks: Sequence[EpochCallback] = (),
    description: str = "train",
    reinitialize: bool = True,
) -> TrainResult:
    """Fit ``model`` on the training frames ``(T, n, 3)``; the model is left on the device.

    Args:
        model: a :class:`MeshAutoencoder`; a ``closed_form`` one is fitted by ``model.fit``.
        train_vertices: training frames of the model's connectivity.
        settings: optimization settings.
        checkpoint_path: where to keep the resumable checkpoint. If it exists and carries the
            same ``fingerprint``, training resumes after its epoch (a finished run returns at
            once); a checkpoint with another fingerprint is ignored and overwritten.
        fingerprint: identifies the configuration (e.g. a hash of the resolved config).
        callbacks: called as ``callback(epoch, {"train_loss": ...})`` after every epoch
            (epochs count from 1).
        description: label of the progress bar and of error messages.
        reinitialize: re-draw the initial weights (every submodule's ``reset_parameters``) after
            seeding, so that the seed alone fixes the initialization whatever the global RNG
            state was when the model was built; False keeps given weights (fine-tuning).

    Raises:
        TrainingDivergedError: the loss became NaN/inf (message names epoch and batch).
    """
    if settings.threads > 0:
        torch.set_num_threads(settings.threads)
    device = resolve_device(settings.device)
    seed_everything(settings.seed)
    if reinitialize:
        for module in model.modules():
            if module is not model and hasattr(module, "reset_parameters"):
                module.reset_parameters()
    model.to(device)
    data = _as_tensor(train_vertices, device)
    model.check_input(data)
    if data.shape[0] == 0:
        raise ValueError(f"{description}: no training frames")
    checkpoint_path = None if checkpoint_path is None else Path(checkpoint_path)

    if model.closed_form:
        return _fit_closed_form(model, data, settings, checkpoint_path, fingerprint, callbacks, device)

    model.setup(data)
    # the fused kernel is several times faster than the per-tensor loop on CPU as on CUDA
    optimizer = torch.optim.Adam(model.parameters(), lr=settings.lr, weight_decay=settings.weight_decay,
                                 fused=device.type in ("cpu", "cuda"))
    result = TrainResult(device=str(device))
    start_epoch = 0
    if checkpoint_path is not None and checkpoint_path.exists():
        payload = load_checkpoint(checkpoint_path, map_location=device)
        if payload.get("fingerprint") == fingerprint:
            model.load_state_dict(payload["model"])
            optimizer.load_state_dict(payload["optimizer"])
            _set_rng_state(payload["rng"])
            result.history = list(payload["history"])
            start_epoch = int(payload["epoch"])
            result.resumed_from_epoch = start_epoch
            log.info("%s: resuming after epoch %d from %s", description, start_epoch, checkpoint_path)
        else:
            log.warning("%s: %s belongs to another configuration; starting afresh", description, checkpoint_path)

    def save(epoch: int) -> None:
        if checkpoint_path is not None:
            _save_checkpoint(checkpoint_path, {
                "format": CHECKPOINT_FORMAT, "fingerprint": fingerprint, "epoch": epoch,
                "closed_form": False, "model": model.state_dict(),
                "optimizer": optimizer.state_dict(), "rng": _rng_state(), "history": result.history,
            })

    n_frames = data.shape[0]
    bar = tqdm(range(start_epoch + 1, settings.epochs + 1), desc=description, disable=not settings.progress,
               initial=start_epoch, total=settings.epochs, leave=False)
    for epoch in bar:
        model.train()
        order = epoch_permutation(n_frames, settings.seed, epoch).to(device)
        total, seen = 0.0, 0
        for batch_index, start in enumerate(range(0, n_frames, settings.batch_size)):
            batch = data[order[start : start + settings.batch_size]]
            loss = model.loss(batch, model(batch))
            if not torch.isfinite(loss):
                raise TrainingDivergedError(
                    f"{description}: loss became {loss.item()} at epoch {epoch}, batch {batch_index + 1} "
                    f"(lr={settings.lr}); lower train.lr or check the input data"
                )
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            total += loss.item() * batch.shape[0]
            seen += batch.shape[0]
        metrics = {"train_loss": total / seen}
        result.history.append(metrics)
        bar.set_postfix(loss=f"{metrics['train_loss']:.3g}")
        for callback in callbacks:
            callback(epoch, metrics)
        if epoch == settings.epochs or (settings.checkpoint_every and epoch % settings.checkpoint_every == 0):
            save(epoch)
    bar.close()
    model.eval()
    return result


def _fit_closed_form(
    model: MeshAutoencoder,
    data: torch.Tensor,
    settings: TrainSettings,
    checkpoint_path: Path | None,
    fingerprint: str,
    callbacks: Sequence[EpochCallback],
    device: torch.device,
) -> TrainResult:
    """One closed-form ``fit``; logged as a single epoch with the training reconstruction loss."""
    with torch.no_grad():
        model.fit(data)
        model.eval()
        loss = float(model.loss(data, model(data)))
    metrics = {"train_loss": loss}
    for callback in callbacks:
        callback(1, metrics)
    if checkpoint_path is not None:
        _save_checkpoint(checkpoint_path, {
            "format": CHECKPOINT_FORMAT, "fingerprint": fingerprint, "epoch": 1, "closed_form": True,
            "model": model.state_dict(), "history": [metrics],
        })
    return TrainResult(history=[metrics], device=str(device))
