"""Saving and loading the trained models of one run (one per connectivity, or one for all).

A bundle is a ``torch.save`` file holding, per sequence name, the model's build spec (the
registry name and constructor arguments recorded by :func:`meshae.models.base.build_model`)
and its state dict — tensors and plain containers only, so it loads with
``torch.load(weights_only=True)``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import torch

from meshae.models.base import MeshAutoencoder, build_model
from meshae.utils.atomic import atomic_path

__all__ = ["save_model_bundle", "load_model_bundle"]

BUNDLE_FORMAT = 1


def save_model_bundle(path: str | Path, models: Mapping[str, MeshAutoencoder], info: Mapping | None = None) -> Path:
    """Write ``{sequence name: model}`` atomically; every model must come from ``build_model``."""
    entries = {}
    for name, model in models.items():
        spec = getattr(model, "build_spec", None)
        if spec is None:
            raise ValueError(f"model for {name!r} was not built by meshae.models.build_model (no build_spec)")
        state = {key: value.detach().cpu() for key, value in model.state_dict().items()}
        entries[name] = {"spec": spec, "state": state}
    path = Path(path)
    with atomic_path(path) as tmp:
        torch.save({"format": BUNDLE_FORMAT, "models": entries, "info": dict(info or {})}, tmp)
    return path


def load_model_bundle(path: str | Path, device: str | torch.device = "cpu") -> dict[str, MeshAutoencoder]:
    """Rebuild the models of a bundle, in eval mode, on ``device``."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: model bundle not found")
    payload = torch.load(path, map_location="cpu", weights_only=True)
    if not isinstance(payload, dict) or payload.get("format") != BUNDLE_FORMAT:
        raise ValueError(f"{path}: not a meshae model bundle (format {BUNDLE_FORMAT})")
    models = {}
    for name, entry in payload["models"].items():
        spec = entry["spec"]
        model = build_model(spec["name"], spec["n_vertices"], spec["latent_dim"], **spec["params"])
        model.load_state_dict(entry["state"])
        models[name] = model.to(device).eval()
    return models
