"""MeshConv, the fully convolutional mesh autoencoder of Zhou et al. [ZWL+20] (§4.2, §8.1; Tables 8.1, 8.2).

A mesh autoencoder without fully connected layers: spatially varying convolutions
(:class:`meshae.nn.vcconv.VariantConv`) on a strided vertex sampling of the template
(:mod:`.vertex_sampling`), whose code is ``latent_dim`` channels on each vertex of the coarsest
level — the *latent vertices*, so the code is local (Table 8.1's ``9 · 454`` for the horse). With
the default settings (two sampling steps of stride 2, receptive fields of radius 2)::

    input                                   (n_0, 3)
    conv   level 0, 1-ring, ELU             (n_0, 32)
    pool   level 0 → 1, radius 2, ELU       (n_1, 64)
    pool   level 1 → 2, radius 2, ELU       (n_2, 128)
    conv   level 2, 1-ring                  (n_2, 9)      the code: hr = 9 · n_2
    conv   level 2, 1-ring, ELU             (n_2, 128)
    unpool level 2 → 1, radius 2, ELU       (n_1, 64)
    unpool level 1 → 0, radius 2, ELU       (n_0, 32)
    conv   level 0, 1-ring                  (n_0, 3)

every layer with the residual path of rate 0.9 and a basis of ``M = 17`` kernels. The
sampling gives the horse 8,431 → 2,274 → 442 vertices and the camel 21,887 → 5,800 → 1,096
(the thesis's code sizes: 9 · 454 and 9 · 1,122 — the centers depend on where the breadth-first
search starts, which the authors draw at random). Two sampling steps are what those sizes imply;
a third would leave 69 vertices on the horse.

Where the thesis is silent and we chose:

* Channels ``32-64-128`` / ``128-64-32``, ``M = 17``, residual rate 0.9 and radius 2 are the
  settings of the authors' released configurations for D-FAUST-sized meshes; the thesis gives
  none of them. Its 4,076,917 parameters for FAUST (6,890 vertices, code 9 · 400) cannot be checked
  without FAUST; ``tests/models/test_meshconv.py`` records our counts for SYN and the horse.
* Loss and optimizer: the shared loop's Adam on the vertex-wise MSE of eq. (2.3); the authors
  train with an L1 loss plus a Laplacian term at lr 1e-4 (their configuration), many more steps.
* Normalization: the whole mesh to zero mean and unit standard deviation (§8.1).
* The latent vertices default to vertex 0 (the authors' fallback when none is marked).
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np
import torch
from torch import nn

from meshae.models.base import ConnectivityInfo, register_model
from meshae.models.baselines.sampling import HierarchicalMeshAutoencoder
from meshae.models.baselines.vertex_sampling import VertexSamplingHierarchy, vertex_sampling_hierarchy
from meshae.nn.vcconv import VariantConv

__all__ = ["MeshConv"]


class _MeshConvNetwork(nn.Module):
    """Encoder and decoder layers of one MeshConv (module docstring) on one sampling hierarchy."""

    def __init__(self, hierarchy: VertexSamplingHierarchy, encoder_channels: Sequence[int],
                 decoder_channels: Sequence[int], latent_dim: int, basis_size: int, residual_rate: float):
        super().__init__()
        levels, sizes = hierarchy.n_levels, hierarchy.sizes

        def layer(c_in, c_out, table, n_in, activation=True):
            return VariantConv(c_in, c_out, table, n_in, basis_size, residual_rate, activation)

        enc = [3, *encoder_channels]
        encoder = [layer(enc[0], enc[1], hierarchy.conv[0], sizes[0])]
        encoder += [layer(enc[i + 1], enc[i + 2], hierarchy.pool[i], sizes[i]) for i in range(levels)]
        encoder.append(layer(enc[-1], latent_dim, hierarchy.conv[levels], sizes[levels], activation=False))
        dec = [latent_dim, *decoder_channels]
        decoder = [layer(dec[0], dec[1], hierarchy.conv[levels], sizes[levels])]
        decoder += [layer(dec[s + 1], dec[s + 2], hierarchy.unpool[levels - 1 - s], sizes[levels - s])
                    for s in range(levels)]
        decoder.append(layer(dec[-1], 3, hierarchy.conv[0], sizes[0], activation=False))
        self.encoder, self.decoder = nn.ModuleList(encoder), nn.ModuleList(decoder)
        self.n_latent, self.latent_dim = sizes[levels], int(latent_dim)

    def encode(self, inputs: torch.Tensor) -> torch.Tensor:
        x = inputs.transpose(0, 1)  # node-major (n, B, 3)
        for conv in self.encoder:
            x = conv(x)
        return x.transpose(0, 1).reshape(inputs.shape[0], self.n_latent * self.latent_dim)

    def decode(self, latent: torch.Tensor) -> torch.Tensor:
        x = latent.reshape(latent.shape[0], self.n_latent, self.latent_dim).transpose(0, 1)
        for conv in self.decoder:
            x = conv(x)
        return x.transpose(0, 1)


@register_model("meshconv")
class MeshConv(HierarchicalMeshAutoencoder):
    """MeshConv [ZWL+20] for one connectivity (module docstring); the code of a mesh is
    ``latent_dim`` channels on each latent vertex, ``hr = latent_dim · n_L`` (:attr:`code_size`).

    Args:
        n_vertices: ``n`` of the connectivity.
        latent_dim: code channels per latent vertex (9 in Table 8.1).
        encoder_channels: widths after the first convolution and after each sampling step (``levels + 1`` entries).
        decoder_channels: widths after the first decoder convolution and after each unpooling.
        levels: sampling steps.
        stride, radius_pool, radius_unpool: the sampling (:func:`.vertex_sampling.vertex_sampling_hierarchy`).
        basis_size: ``M``, kernels in each layer's weight basis.
        residual_rate: weight ``r`` of the residual path (0: none).
        latent_vertices: template vertices kept on every level.
        loss: ``"mse"`` (eq. 2.3, default) or ``"l1"`` (the papers' loss; :meth:`MeshAutoencoder.loss`).
    """

    def __init__(self, n_vertices: int, latent_dim: int = 9, encoder_channels: Sequence[int] = (32, 64, 128),
                 decoder_channels: Sequence[int] = (128, 64, 32), levels: int = 2, stride: int = 2,
                 radius_pool: int = 2, radius_unpool: int = 2, basis_size: int = 17, residual_rate: float = 0.9,
                 latent_vertices: Sequence[int] = (0,), loss: str = "mse"):
        super().__init__(n_vertices, latent_dim)
        self.set_loss_kind(loss)
        self.encoder_channels = [int(c) for c in encoder_channels]
        self.decoder_channels = [int(c) for c in decoder_channels]
        for name, channels in (("encoder_channels", self.encoder_channels), ("decoder_channels", self.decoder_channels)):
            if len(channels) != levels + 1 or any(c < 1 for c in channels):
                raise ValueError(f"{name} needs {levels + 1} positive widths for {levels} sampling steps, got {channels}")
        self.sampling = dict(levels=int(levels), stride=int(stride), radius_pool=int(radius_pool),
                             radius_unpool=int(radius_unpool), latent_vertices=[int(v) for v in latent_vertices])
        if any(not 0 <= v < self.n_vertices for v in self.sampling["latent_vertices"]):
            raise ValueError(f"latent_vertices {self.sampling['latent_vertices']} lie outside 0..{self.n_vertices - 1}")
        self.basis_size, self.residual_rate = int(basis_size), float(residual_rate)
        self.network: _MeshConvNetwork | None = None

    @property
    def code_size(self) -> int:
        """``hr = latent_dim · n_L`` (Table 8.1), once the model knows its mesh."""
        return self.latent_dim * self._require_context().sizes[-1]

    def compute_hierarchy(self, info: ConnectivityInfo) -> VertexSamplingHierarchy:
        return vertex_sampling_hierarchy(info.faces, info.n_vertices, **self.sampling)

    def restore_hierarchy(self, arrays: Mapping[str, Any], info: ConnectivityInfo) -> VertexSamplingHierarchy:
        hierarchy = VertexSamplingHierarchy.from_arrays(arrays)
        settings = {**hierarchy.params, "levels": hierarchy.n_levels, "latent_vertices": hierarchy.latent_vertices.tolist()}
        wanted = {**self.sampling, "latent_vertices": sorted(set(self.sampling["latent_vertices"]))}
        if hierarchy.sizes[0] != info.n_vertices or settings != wanted:
            raise ValueError(f"the saved vertex sampling (sizes {hierarchy.sizes}, {settings}) does not fit "
                             f"{info.key!r} ({info.n_vertices} vertices, {wanted})")
        return hierarchy

    def build_network(self, hierarchy: VertexSamplingHierarchy, restored: Mapping[str, Any]) -> None:
        self.network = _MeshConvNetwork(hierarchy, self.encoder_channels, self.decoder_channels, self.latent_dim,
                                        self.basis_size, self.residual_rate)
