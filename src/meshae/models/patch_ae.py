"""Patch FC-AE: a joint, gradient-trained autoencoder of semi-regular patches (§5.2 without convolutions).

The nonlinear sibling of :mod:`meshae.models.patch_pca`: every zero-mean level-``rl`` patch
(§8.4) of every SR mesh of the collection goes through one shared MLP encoder to ``hr_p``
values and back through one shared MLP decoder; the shape embedding is the concatenation of
its patch codes (§5.2.4), and the reconstruction reassembles the decoded patches, their centres
added back and shared vertices averaged. It is what CoSMA is once its hexagonal / Chebyshev
convolutions and pooling (§5.2.1–5.2.3) are replaced by dense layers: the reference that tells
what the convolutions add, and the smallest model that exercises the joint training path
(batches of several connectivities, resume, context saved with the bundle).
"""

from __future__ import annotations

from typing import Sequence

import torch

from meshae.models.base import register_model
from meshae.models.fc_ae import _ACTIVATIONS, _mlp
from meshae.models.patch_pca import PatchModel

__all__ = ["PatchAutoencoder"]


@register_model("patch_fc_ae")
class PatchAutoencoder(PatchModel):
    """Shared MLP on centred SR patches.

    Args:
        latent_dim: ``hr_p``, code size per patch.
        level: SR refinement level of the patches.
        hidden: widths of the encoder's hidden layers (the decoder mirrors them).
        activation: ``"elu"``, ``"relu"`` or ``"tanh"``.
    """

    def __init__(self, latent_dim: int, level: int = 4, hidden: Sequence[int] = (64,), activation: str = "elu"):
        super().__init__(latent_dim, level)
        if activation not in _ACTIVATIONS:
            raise ValueError(f"unknown activation {activation!r}; choose from {sorted(_ACTIVATIONS)}")
        dim = 3 * self.patch_size
        hidden = [int(width) for width in hidden]
        self.encoder = _mlp([dim, *hidden, self.latent_dim], activation)
        self.decoder = _mlp([self.latent_dim, *reversed(hidden), dim], activation)

    def encode(self, inputs: torch.Tensor, key: str | None = None) -> torch.Tensor:
        codes = self.encoder(inputs.reshape(*inputs.shape[:2], -1))
        return codes.reshape(inputs.shape[0], -1)

    def decode(self, latent: torch.Tensor, key: str | None = None) -> torch.Tensor:
        codes = latent.reshape(latent.shape[0], -1, self.latent_dim)
        return self.decoder(codes).reshape(*codes.shape[:2], self.patch_size, 3)
