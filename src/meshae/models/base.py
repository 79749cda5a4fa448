"""The interface every mesh autoencoder implements (§3.3, eq. (3.9)).

An autoencoder maps the vertex positions ``V`` of a mesh, ``(B, n, 3)``, through an encoder
``en`` to a hidden representation ``h`` of size ``hr`` and back through a decoder ``de``:
``f(V) = de(en(V)) ≈ V``. :class:`MeshAutoencoder` fixes the method names the shared
training loop (:mod:`meshae.training`) and the evaluation (:mod:`meshae.studies.reconstruction`)
call, so that a new model only implements ``encode`` / ``decode`` (and optionally ``loss``,
``setup`` or a closed-form ``fit``).

Models know no files and no configs: they are plain ``torch.nn.Module`` objects built from
keyword arguments; the run layer turns a config into those arguments.
"""

from __future__ import annotations

from typing import ClassVar

import torch
from torch import nn

__all__ = ["MeshAutoencoder", "MODEL_REGISTRY", "register_model", "build_model"]


class MeshAutoencoder(nn.Module):
    """Base class: ``encode (B, n, 3) -> (B, hr)``, ``decode (B, hr) -> (B, n, 3)``.

    Class attributes:
        closed_form: the model is fitted by :meth:`fit` (e.g. PCA through an SVD) instead of
            by gradient descent; the training loop then calls ``fit`` once.
        per_connectivity: the model handles meshes of one connectivity only, so a dataset of
            several connectivities (GALLOP animals, BEAMS components) gets one model per
            connectivity — as the thesis does for its baselines (§8.1).
    """

    closed_form: ClassVar[bool] = False
    per_connectivity: ClassVar[bool] = True

    def __init__(self, n_vertices: int, latent_dim: int):
        super().__init__()
        if n_vertices < 1:
            raise ValueError(f"n_vertices must be positive, got {n_vertices}")
        if latent_dim < 1:
            raise ValueError(f"latent_dim (hr) must be positive, got {latent_dim}")
        self.n_vertices = int(n_vertices)
        self.latent_dim = int(latent_dim)

    def encode(self, vertices: torch.Tensor) -> torch.Tensor:  # pragma: no cover - abstract
        raise NotImplementedError

    def decode(self, latent: torch.Tensor) -> torch.Tensor:  # pragma: no cover - abstract
        raise NotImplementedError

    def forward(self, vertices: torch.Tensor) -> torch.Tensor:
        """Reconstruction ``de(en(V))`` of eq. (3.9)."""
        return self.decode(self.encode(vertices))

    def loss(self, vertices: torch.Tensor, reconstruction: torch.Tensor) -> torch.Tensor:
        """Training loss: the vertex-wise mean squared error, eq. (2.3), over the batch."""
        return torch.mean((reconstruction - vertices) ** 2)

    def setup(self, train_vertices: torch.Tensor) -> None:
        """Hook called once with all training frames before training (statistics buffers)."""

    def fit(self, train_vertices: torch.Tensor) -> None:
        """Closed-form fit on all training frames ``(T, n, 3)``; only for ``closed_form`` models."""
        raise NotImplementedError(f"{type(self).__name__} is trained by gradient descent, not fit()")

    def check_input(self, vertices: torch.Tensor) -> None:
        """Raise a ValueError naming the expected layout when ``vertices`` do not fit the model."""
        if vertices.ndim != 3 or vertices.shape[1:] != (self.n_vertices, 3):
            raise ValueError(
                f"{type(self).__name__} expects vertices of shape (B, {self.n_vertices}, 3), "
                f"got {tuple(vertices.shape)}"
            )


MODEL_REGISTRY: dict[str, type[MeshAutoencoder]] = {}


def register_model(name: str):
    """Class decorator: make a model buildable by name (:func:`build_model`)."""

    def decorate(cls: type[MeshAutoencoder]) -> type[MeshAutoencoder]:
        if name in MODEL_REGISTRY and MODEL_REGISTRY[name] is not cls:
            raise ValueError(f"model name {name!r} is already registered to {MODEL_REGISTRY[name].__name__}")
        MODEL_REGISTRY[name] = cls
        cls.registry_name = name
        return cls

    return decorate


def build_model(name: str, n_vertices: int, latent_dim: int, **params) -> MeshAutoencoder:
    """Instantiate a registered model; unknown names list the known ones."""
    import meshae.models  # noqa: F401  (registers the built-in models)

    if name not in MODEL_REGISTRY:
        raise ValueError(f"unknown model {name!r}; known models: {sorted(MODEL_REGISTRY)}")
    model = MODEL_REGISTRY[name](n_vertices=n_vertices, latent_dim=latent_dim, **params)
    # what rebuilds the same module from a saved state dict (see meshae.training.bundle)
    model.build_spec = {"name": name, "n_vertices": int(n_vertices), "latent_dim": int(latent_dim), "params": dict(params)}
    return model
