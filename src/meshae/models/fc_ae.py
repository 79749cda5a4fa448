"""A small fully connected mesh autoencoder (§3.3, Fig. 3.3): MLP encoder and decoder.

``en: R^{3n} -> R^{hr}`` and ``de: R^{hr} -> R^{3n}`` are multilayer perceptrons with mirrored
hidden widths. Inputs are standardized with training-set statistics — the mean shape and one
scalar standard deviation over all coordinates — in the spirit of §8.1, where the baselines
see "the entire mesh [normalized] to zero mean and standard deviation of one"; a per-vertex
standardization is avoided for the reason given there (it would erase the deformation).
Trained by gradient descent in the shared loop; one model per connectivity.
"""

from __future__ import annotations

from typing import Sequence

import torch
from torch import nn

from meshae.models.base import MeshAutoencoder, register_model

__all__ = ["FullyConnectedAutoencoder"]

_ACTIVATIONS = {"elu": nn.ELU, "relu": nn.ReLU, "tanh": nn.Tanh}


def _mlp(widths: Sequence[int], activation: str, dropout: float = 0.0) -> nn.Sequential:
    """Linear layers between consecutive widths; activation (and dropout) between, not after, them."""
    layers: list[nn.Module] = []
    for index, (width_in, width_out) in enumerate(zip(widths[:-1], widths[1:])):
        layers.append(nn.Linear(width_in, width_out))
        if index < len(widths) - 2:
            layers.append(_ACTIVATIONS[activation]())
            if dropout > 0:
                layers.append(nn.Dropout(dropout))
    return nn.Sequential(*layers)


@register_model("fc_ae")
class FullyConnectedAutoencoder(MeshAutoencoder):
    """MLP autoencoder on flattened vertex positions.

    Args:
        n_vertices: ``n`` of the connectivity.
        latent_dim: ``hr``.
        hidden: widths of the encoder's hidden layers (the decoder mirrors them).
        activation: ``"elu"``, ``"relu"`` or ``"tanh"``.
        dropout: dropout probability after the encoder's hidden layers (0 = none).
    """

    def __init__(
        self,
        n_vertices: int,
        latent_dim: int,
        hidden: Sequence[int] = (128,),
        activation: str = "elu",
        dropout: float = 0.0,
    ):
        super().__init__(n_vertices, latent_dim)
        if activation not in _ACTIVATIONS:
            raise ValueError(f"unknown activation {activation!r}; choose from {sorted(_ACTIVATIONS)}")
        if not 0.0 <= dropout < 1.0:
            raise ValueError(f"dropout must lie in [0, 1), got {dropout}")
        hidden = [int(width) for width in hidden]
        if any(width < 1 for width in hidden):
            raise ValueError(f"hidden widths must be positive, got {hidden}")
        dim = 3 * self.n_vertices
        self.encoder = _mlp([dim, *hidden, self.latent_dim], activation, dropout)
        self.decoder = _mlp([self.latent_dim, *reversed(hidden), dim], activation)
        self.register_buffer("mean_shape", torch.zeros(dim))
        self.register_buffer("scale", torch.ones(()))

    def setup(self, train_vertices: torch.Tensor) -> None:
        """Mean shape and scalar standard deviation of the training frames."""
        self.check_input(train_vertices)
        flat = train_vertices.reshape(train_vertices.shape[0], -1).to(self.mean_shape.dtype)
        self.mean_shape.copy_(flat.mean(dim=0))
        std = (flat - self.mean_shape).std() if flat.shape[0] > 1 else flat.new_tensor(0.0)
        self.scale.fill_(float(std) if float(std) > 0 else 1.0)

    def encode(self, vertices: torch.Tensor) -> torch.Tensor:
        self.check_input(vertices)
        flat = vertices.reshape(vertices.shape[0], -1)
        return self.encoder((flat - self.mean_shape) / self.scale)

    def decode(self, latent: torch.Tensor) -> torch.Tensor:
        flat = self.decoder(latent) * self.scale + self.mean_shape
        return flat.reshape(latent.shape[0], self.n_vertices, 3)
