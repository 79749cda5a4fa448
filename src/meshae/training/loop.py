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
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Protocol, Sequence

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
    "epoch_batches",
    "reinitialize_parameters",
    "train_model",
    "load_checkpoint",
]

log = logging.getLogger(__name__)
CHECKPOINT_FORMAT = 1


class TrainingDivergedError(RuntimeError):
    """The loss became NaN or infinite; the message names the epoch and the batch."""


class EpochCallback(Protocol):
    """Called after every epoch with the epoch's metrics. A callback may add entries to
    ``metrics`` (e.g. a test error): the dict is the one kept in the history, so later callbacks,
    the checkpoint and the returned history see them."""

    def __call__(self, epoch: int, metrics: dict[str, float]) -> None: ...


@dataclass
class TrainSettings:
    """Optimization settings (Adam, as every model of §8.1 uses).

    Attributes:
        epochs: number of passes over the training frames.
        batch_size: frames per step (the last batch of an epoch may be smaller).
        lr: Adam learning rate (of the first epoch).
        lr_decay: step decay factor: the learning rate of epoch ``e`` (from 1) is
            ``lr · lr_decay ** ((e - 1) // lr_decay_every)`` (the CCLB-AE authors: 0.7 every 55
            epochs on GALLOP); 1 or ``lr_decay_every = 0``: constant.
        lr_decay_every: epochs between decays (0 = never).
        weight_decay: Adam weight decay.
        betas: Adam's ``(beta1, beta2)``; torch's default (0.9, 0.999), the CCLB-AE authors'
            (0.9, 0.99) (DISCO-AE's GALLOP config: ``b1``, ``b2``).
        seed: seeds initialization, batch order and dropout.
        device: ``"auto"``, ``"cpu"`` or ``"cuda"`` (also ``"cuda:1"``).
        checkpoint_every: write a resumable checkpoint every this many epochs (0 = only at the end).
        threads: torch intra-op threads (0 = leave torch's default).
        progress: show a tqdm progress bar over epochs (rate, ETA, loss); false (Snakemake jobs,
            whose output is a log file) logs a line with rate and ETA every ~30 s instead.
    """

    epochs: int = 10
    batch_size: int = 16
    lr: float = 1e-3
    lr_decay: float = 1.0
    lr_decay_every: int = 0
    weight_decay: float = 0.0
    betas: tuple[float, float] = (0.9, 0.999)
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
        self.betas = tuple(float(beta) for beta in self.betas)
        if len(self.betas) != 2 or not all(0 <= beta < 1 for beta in self.betas):
            raise ValueError(f"train.betas must be two numbers in [0, 1), got {list(self.betas)}")
        if not 0 < self.lr_decay <= 1 or self.lr_decay_every < 0:
            raise ValueError(f"train.lr_decay must lie in (0, 1] and train.lr_decay_every be >= 0, "
                             f"got {self.lr_decay}, {self.lr_decay_every}")

    def lr_at(self, epoch: int) -> float:
        """The learning rate of ``epoch`` (counted from 1) under the step decay."""
        if self.lr_decay_every == 0:
            return self.lr
        return self.lr * self.lr_decay ** ((epoch - 1) // self.lr_decay_every)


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


def epoch_batches(sizes: Mapping[str, int], batch_size: int | Mapping[str, int], seed: int, epoch: int,
                  passes: int = 1) -> list[tuple[str, torch.Tensor]]:
    """The batches of one epoch over (connectivity, frame) pairs, a function of ``(seed, epoch)`` only.

    Frames of different connectivities have different vertex counts, so a batch holds frames
    of one connectivity: each connectivity's frames are shuffled and cut into batches (of
    ``batch_size`` frames, or ``batch_size[key]`` per connectivity), and the batches of all
    connectivities are shuffled together, so that a joint model sees the connectivities
    interleaved. With one connectivity and one pass this is :func:`epoch_permutation` cut into
    consecutive batches. ``passes > 1`` runs over the frames that many times, each pass shuffled anew.
    """
    batches: list[tuple[str, torch.Tensor]] = []
    for index, (key, size) in enumerate(sizes.items()):
        step = int(batch_size[key] if isinstance(batch_size, Mapping) else batch_size)
        for rep in range(passes):
            order = epoch_permutation(size, seed + 7919 * index + 1_000_033 * rep, epoch)
            batches += [(key, order[start : start + step]) for start in range(0, size, step)]
    if len(batches) > 1 and (len(sizes) > 1 or passes > 1):
        generator = torch.Generator().manual_seed(seed * 1_000_003 + epoch + 104_729)
        batches = [batches[i] for i in torch.randperm(len(batches), generator=generator).tolist()]
    return batches


def reinitialize_parameters(model: torch.nn.Module) -> list[str]:
    """Call ``reset_parameters`` of every outermost submodule that has one, and not of the
    submodules below it: a layer that initializes its children its own way (Xavier with a gain
    in :class:`meshae.nn.chebconv.ChebConv`) must not have them re-drawn with torch's defaults
    afterwards (``model.modules()`` visits parents before children). Returns the names reset."""
    reset: list[str] = []
    for name, module in model.named_modules():
        if module is model or not hasattr(module, "reset_parameters"):
            continue
        if any(name.startswith(f"{parent}.") for parent in reset):
            continue
        module.reset_parameters()
        reset.append(name)
    return reset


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


def _duration(seconds: float) -> str:
    seconds = int(round(seconds))
    hours, rest = divmod(seconds, 3600)
    return f"{hours}h{rest // 60:02d}m" if hours else f"{rest // 60}m{rest % 60:02d}s"


class _EpochLog:
    """Progress as log lines — epoch, loss, seconds per epoch, ETA — after the first epoch, then
    every ``every`` seconds and at the last epoch (for log files, where a tqdm bar is noise)."""

    def __init__(self, description: str, start_epoch: int, epochs: int, every: float = 30.0):
        self.description, self.start_epoch, self.epochs, self.every = description, start_epoch, epochs, every
        self.began = self.last = time.perf_counter()

    def __call__(self, epoch: int, loss: float) -> None:
        now = time.perf_counter()
        if epoch not in (self.start_epoch + 1, self.epochs) and now - self.last < self.every:
            return
        self.last = now
        per_epoch = (now - self.began) / max(epoch - self.start_epoch, 1)
        log.info("%s: epoch %d/%d, loss %.4g, %.2f s/epoch, ETA %s", self.description, epoch, self.epochs, loss,
                 per_epoch, _duration(per_epoch * (self.epochs - epoch)))


def _training_frames(model: MeshAutoencoder, train_vertices, device: torch.device, description: str) -> dict[str, torch.Tensor]:
    """``{key: (T_k, n_k, 3)}`` float32 tensors on the device, checked against the model."""
    if not isinstance(train_vertices, Mapping):
        train_vertices = {None: train_vertices}
    data = {key: _as_tensor(frames, device) for key, frames in train_vertices.items()}
    if not data or all(frames.shape[0] == 0 for frames in data.values()):
        raise ValueError(f"{description}: no training frames")
    for key, frames in data.items():
        model.check_input(frames, key)
    return {key: frames for key, frames in data.items() if frames.shape[0] > 0}


def train_model(
    model: MeshAutoencoder,
    train_vertices: np.ndarray | torch.Tensor | Mapping[str, np.ndarray | torch.Tensor],
    settings: TrainSettings,
    checkpoint_path: str | Path | None = None,
    fingerprint: str = "",
    callbacks: Sequence[EpochCallback] = (),
    description: str = "train",
    reinitialize: bool = True,
) -> TrainResult:
    """Fit ``model`` on its training frames; the model is left on the device.

    Args:
        model: a :class:`MeshAutoencoder`; a ``closed_form`` one is fitted by ``model.fit``.
        train_vertices: the training frames ``(T, n, 3)`` of a per-connectivity model, or
            ``{connectivity key: (T_k, n_k, 3)}`` for a joint model (keys it knows through
            ``add_connectivity``); batches are drawn by :func:`epoch_batches`.
        settings: optimization settings.
        checkpoint_path: where to keep the resumable checkpoint. If it exists and carries the
            same ``fingerprint``, training resumes after its epoch (a finished run returns at
            once); a checkpoint with another fingerprint is ignored and overwritten.
        fingerprint: identifies the configuration (e.g. a hash of the resolved config).
        callbacks: called as ``callback(epoch, {"train_loss": ..., "train_loss/<key>": ...})``
            after every epoch (epochs count from 1).
        description: label of the progress bar and of error messages.
        reinitialize: re-draw the initial weights (every submodule's ``reset_parameters``) after
            seeding, so that the seed alone fixes the initialization whatever the global RNG
            state was when the model was built; False keeps given weights (fine-tuning).

    Raises:
        TrainingDivergedError: the loss became NaN/inf (message names epoch, batch and connectivity).
    """
    if settings.threads > 0:
        torch.set_num_threads(settings.threads)
    device = resolve_device(settings.device)
    seed_everything(settings.seed)
    if reinitialize:
        reinitialize_parameters(model)
    model.to(device)
    data = _training_frames(model, train_vertices, device, description)
    checkpoint_path = None if checkpoint_path is None else Path(checkpoint_path)

    n_frames = sum(frames.shape[0] for frames in data.values())
    if model.closed_form:
        log.info("%s: closed-form fit on %d frames (%s)", description, n_frames, device)
        began = time.perf_counter()
        result = _fit_closed_form(model, data, settings, checkpoint_path, fingerprint, callbacks, device)
        log.info("%s: fitted in %.1f s, loss %.4g", description, time.perf_counter() - began, result.final_loss)
        return result

    model.setup(data)
    # the fused kernel is several times faster than the per-tensor loop on CPU as on CUDA
    optimizer = torch.optim.Adam(model.parameters(), lr=settings.lr, betas=settings.betas,
                                 weight_decay=settings.weight_decay, fused=device.type in ("cpu", "cuda"))
    result = TrainResult(device=str(device))
    start_epoch = _resume(model, optimizer, result, checkpoint_path, fingerprint, device, description)

    def save(epoch: int) -> None:
        if checkpoint_path is not None:
            _save_checkpoint(checkpoint_path, {
                "format": CHECKPOINT_FORMAT, "fingerprint": fingerprint, "epoch": epoch,
                "closed_form": False, "model": model.state_dict(),
                "optimizer": optimizer.state_dict(), "rng": _rng_state(), "history": result.history,
            })

    sizes = {key: frames.shape[0] for key, frames in data.items()}
    batch_sizes = {key: model.frames_per_batch(key, settings.batch_size) for key in sizes}
    if start_epoch < settings.epochs:
        log.info("%s: training epochs %d-%d on %d frames, batch size %s (%s)", description, start_epoch + 1,
                 settings.epochs, n_frames, settings.batch_size, device)
    bar = tqdm(range(start_epoch + 1, settings.epochs + 1), desc=description, disable=not settings.progress,
               initial=start_epoch, total=settings.epochs, leave=False)
    epoch_log = None if settings.progress else _EpochLog(description, start_epoch, settings.epochs)
    for epoch in bar:
        batches = epoch_batches(sizes, batch_sizes, settings.seed, epoch, passes=model.passes_per_epoch())
        epoch_began = time.perf_counter()
        metrics = _train_epoch(model, optimizer, data, batches, epoch, settings, description)
        metrics["epoch_seconds"] = time.perf_counter() - epoch_began  # Table 8.10's runtime, resumed runs included
        result.history.append(metrics)
        bar.set_postfix(loss=f"{metrics['train_loss']:.3g}")
        if epoch_log is not None:
            epoch_log(epoch, metrics["train_loss"])
        for callback in callbacks:
            callback(epoch, metrics)
        if epoch == settings.epochs or (settings.checkpoint_every and epoch % settings.checkpoint_every == 0):
            save(epoch)
    bar.close()
    model.eval()
    return result


def _resume(model, optimizer, result: TrainResult, checkpoint_path: Path | None, fingerprint: str,
            device: torch.device, description: str) -> int:
    """Load a checkpoint of the same configuration; the epoch it ended (0 = start afresh)."""
    if checkpoint_path is None or not checkpoint_path.exists():
        return 0
    payload = load_checkpoint(checkpoint_path, map_location=device)
    if payload.get("fingerprint") != fingerprint:
        log.warning("%s: %s belongs to another configuration; starting afresh", description, checkpoint_path)
        return 0
    model.load_state_dict(payload["model"])
    model.to(device)
    optimizer.load_state_dict(payload["optimizer"])
    _set_rng_state(payload["rng"])
    result.history = list(payload["history"])
    result.resumed_from_epoch = int(payload["epoch"])
    log.info("%s: resuming after epoch %d from %s", description, result.resumed_from_epoch, checkpoint_path)
    return result.resumed_from_epoch


def _train_epoch(model, optimizer, data: Mapping[Any, torch.Tensor], batches, epoch: int,
                 settings: TrainSettings, description: str) -> dict[str, float]:
    """One pass over the batches; the frame-weighted mean loss, overall and per connectivity."""
    model.train()
    for group in optimizer.param_groups:  # set from the epoch, so a resumed run follows the same schedule
        group["lr"] = settings.lr_at(epoch)
    totals: dict[Any, float] = {key: 0.0 for key in data}
    seen: dict[Any, int] = {key: 0 for key in data}
    for batch_index, (key, index) in enumerate(batches):
        batch = data[key][index.to(data[key].device)]
        loss = model.training_loss(batch, key)
        if not torch.isfinite(loss):
            where = "" if key is None else f", connectivity {key!r}"
            raise TrainingDivergedError(
                f"{description}: loss became {loss.item()} at epoch {epoch}, batch {batch_index + 1}{where} "
                f"(lr={settings.lr}); lower train.lr or check the input data"
            )
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        totals[key] += loss.item() * batch.shape[0]
        seen[key] += batch.shape[0]
    metrics = {"train_loss": sum(totals.values()) / sum(seen.values())}
    if len(data) > 1:
        metrics.update({f"train_loss/{key}": totals[key] / seen[key] for key in data})
    return metrics


def _fit_closed_form(
    model: MeshAutoencoder,
    data: Mapping[Any, torch.Tensor],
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
        total = sum(float(model.loss(frames, model(frames, key), key)) * frames.shape[0] for key, frames in data.items())
        loss = total / sum(frames.shape[0] for frames in data.values())
    metrics = {"train_loss": loss}
    for callback in callbacks:
        callback(1, metrics)
    if checkpoint_path is not None:
        _save_checkpoint(checkpoint_path, {
            "format": CHECKPOINT_FORMAT, "fingerprint": fingerprint, "epoch": 1, "closed_form": True,
            "model": model.state_dict(), "history": [metrics],
        })
    return TrainResult(history=[metrics], device=str(device))
