"""The trained models of one run, saved and loaded as a bundle.

A run trains either one model per connectivity (the baselines) or one joint model for all
connectivities (CoSMA, CCLB-AE, patch PCA): :class:`TrainedModels` holds either and answers
:meth:`TrainedModels.model_for` a sequence name. A bundle is a ``torch.save`` file holding, per
model, its build spec (the registry name and constructor arguments recorded by
:func:`meshae.models.base.build_model`) and its state dict — which includes the connectivities
a model knows (``get_extra_state``), so a joint model reloads with its context and reconstructs
without the training data. Tensors and plain containers only: it loads with
``torch.load(weights_only=True)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

import torch

from meshae.models.base import MeshAutoencoder, build_model
from meshae.utils.atomic import atomic_path

__all__ = ["TrainedModels", "save_model_bundle", "load_model_bundle", "JOINT"]

BUNDLE_FORMAT = 2
JOINT = "joint"


@dataclass
class TrainedModels:
    """One model per sequence, or one joint model for every sequence (also unseen ones)."""

    per_sequence: dict[str, MeshAutoencoder] = field(default_factory=dict)
    joint: MeshAutoencoder | None = None

    def __post_init__(self) -> None:
        if self.joint is not None and self.per_sequence:
            raise ValueError("TrainedModels holds either per-sequence models or one joint model, not both")

    def model_for(self, name: str) -> MeshAutoencoder:
        """The model that reconstructs sequence ``name`` (a joint model for any name)."""
        if self.joint is not None:
            return self.joint
        if name not in self.per_sequence:
            raise ValueError(f"no trained model for sequence {name!r}; have {sorted(self.per_sequence)} "
                             "(a per-connectivity model reconstructs only the connectivity it was trained on)")
        return self.per_sequence[name]

    __getitem__ = model_for

    def units(self) -> dict[str, MeshAutoencoder]:
        """``{sequence name: model}``, or ``{"joint": model}``."""
        return {JOINT: self.joint} if self.joint is not None else dict(self.per_sequence)

    @property
    def n_parameters(self) -> int:
        """Learnable parameters of all distinct models (a joint model counted once)."""
        return sum(p.numel() for model in self.units().values() for p in model.parameters())


def save_model_bundle(path: str | Path, models: TrainedModels | Mapping[str, MeshAutoencoder],
                      info: Mapping | None = None) -> Path:
    """Write the models atomically; every model must come from ``build_model``."""
    if not isinstance(models, TrainedModels):
        models = TrainedModels(per_sequence=dict(models))
    entries = {}
    for name, model in models.units().items():
        spec = getattr(model, "build_spec", None)
        if spec is None:
            raise ValueError(f"model for {name!r} was not built by meshae.models.build_model (no build_spec)")
        state = {key: value.detach().cpu() if torch.is_tensor(value) else value for key, value in model.state_dict().items()}
        entries[name] = {"spec": spec, "state": state}
    path = Path(path)
    with atomic_path(path) as tmp:
        torch.save({"format": BUNDLE_FORMAT, "joint": models.joint is not None, "models": entries,
                    "info": dict(info or {})}, tmp)
    return path


def load_model_bundle(path: str | Path, device: str | torch.device = "cpu") -> TrainedModels:
    """Rebuild the models of a bundle, in eval mode, on ``device``."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: model bundle not found")
    payload = torch.load(path, map_location="cpu", weights_only=True)
    if not isinstance(payload, dict) or payload.get("format") != BUNDLE_FORMAT:
        raise ValueError(f"{path}: not a meshae model bundle (format {BUNDLE_FORMAT}); retrain to rewrite it")
    models = {}
    for name, entry in payload["models"].items():
        spec = entry["spec"]
        model = build_model(spec["name"], spec["n_vertices"], spec["latent_dim"], **spec["params"])
        try:
            model.load_state_dict(entry["state"])
        except RuntimeError as error:  # the model's layout changed since the bundle was written
            raise ValueError(f"{path}: the saved {spec['name']!r} model does not fit the current code ({error}); "
                             "retrain it (delete the run directory)") from None
        models[name] = model.to(device).eval()
    if payload["joint"]:
        return TrainedModels(joint=models[JOINT])
    return TrainedModels(per_sequence=models)
