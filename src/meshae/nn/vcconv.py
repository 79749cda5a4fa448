"""Spatially varying convolution of MeshConv [ZWL+20] (§4.2): kernels sampled from a shared
weight basis with per-vertex coefficients, and the variant-density residual path.

For output vertex ``i`` with receptive field ``N(i)`` (a padded neighbour table,
:mod:`meshae.models.baselines.vertex_sampling`)::

    W_{i,j} = Σ_m α_{i,j,m} B_m                              (B_m: C_out × C_in, M of them)
    y_i     = act( Σ_{j ∈ N(i)} W_{i,j} x_j + b_i )          (per-vertex bias b_i)
    y_i     ← sqrt(1 - r) y_i + sqrt(r) R Σ_{j ∈ N(i)} ρ_{i,j} x_j,   ρ_{i,j} = |p_{i,j}| / Σ_j |p_{i,j}|

The residual (rate ``r``) is the identity when the layer keeps the vertices, and otherwise the
learned density-normalized pooling ``vdPool`` / ``vdUpPool`` of the paper; ``R`` is a learned
``C_out × C_in`` map when the channel count changes. Parameters: ``M · C_in · C_out`` (basis),
``n_out · N · M`` (coefficients, padding slots included, as the authors'), ``n_out · C_out`` (bias),
plus ``n_out · N`` (residual density, resampling layers) and ``C_in · C_out`` (residual map).
Initialization as the authors' code: basis ``N(0, 1)``, coefficients ``N(0, 1) / (N̄ M)`` with
``N̄`` the mean field size, zero bias, density ``N(0, 1) / N̄``, residual map ``N(0, 1) / C_out``.

Evaluation order (hand-written because no library has this layer): the neighbours are gathered
once, ``(n_out, N, B·C_in)``, contracted with the coefficients in one batched product to
``(n_out, M, B·C_in)``, then with the basis in one matrix product — never forming the per-vertex
kernels ``W_{i,j}`` (``n_out · N · C_out · C_in`` numbers). Features are node-major ``(n, B, C)``.
Applying the basis first on the up-sampling layers (``(n_in, M, B·C_out)``, then a coefficient-
weighted sum over the field slots) needs 3-4x fewer multiply-adds in the horse's decoder but
was measured 1.4x slower per training step: its per-slot gathers are memory-bound.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

__all__ = ["VariantConv"]


class VariantConv(nn.Module):
    """One MeshConv layer (module docstring): ``(n_in, B, C_in) → (n_out, B, C_out)``.

    Args:
        in_channels, out_channels: channels.
        neighbors: ``(n_out, N)`` receptive fields (indices into the ``n_in`` inputs; ``n_in`` pads).
        n_in: number of input vertices.
        basis_size: ``M``, kernels in the shared basis.
        residual_rate: ``r`` in ``[0, 1)`` (0: no residual path).
        activation: apply ELU to the convolution (the authors' layers; not the last of encoder / decoder).
    """

    def __init__(self, in_channels: int, out_channels: int, neighbors: np.ndarray, n_in: int, basis_size: int = 17,
                 residual_rate: float = 0.9, activation: bool = True):
        super().__init__()
        neighbors = np.asarray(neighbors, dtype=np.int64)
        if neighbors.ndim != 2 or neighbors.size == 0 or neighbors.min() < 0 or neighbors.max() > n_in:
            raise ValueError(f"neighbors must be a (n_out, N) table of indices in 0..{n_in} ({n_in} pads), "
                             f"got shape {neighbors.shape}")
        if basis_size < 1 or not 0.0 <= residual_rate < 1.0:
            raise ValueError(f"need basis_size >= 1 and residual_rate in [0, 1), got {basis_size}, {residual_rate}")
        self.in_channels, self.out_channels, self.n_in = int(in_channels), int(out_channels), int(n_in)
        self.n_out, self.field_size = neighbors.shape
        self.basis_size, self.residual_rate, self.activation = int(basis_size), float(residual_rate), bool(activation)
        self.register_buffer("neighbors", torch.as_tensor(neighbors), persistent=False)
        self.register_buffer("mask", torch.as_tensor(neighbors < n_in, dtype=torch.float32), persistent=False)
        self.mean_field = max(1, round(float((neighbors < n_in).sum(1).mean())))
        self.basis = nn.Parameter(torch.empty(self.basis_size * self.in_channels, self.out_channels))
        self.coefficients = nn.Parameter(torch.empty(self.n_out, self.field_size, self.basis_size))
        self.bias = nn.Parameter(torch.empty(self.n_out, 1, self.out_channels))
        self.resamples = self.n_out != self.n_in or not np.array_equal(neighbors[:, 0], np.arange(self.n_out))
        self.density = nn.Parameter(torch.empty(self.n_out, self.field_size)) if residual_rate > 0 and self.resamples else None
        self.residual_map = (nn.Parameter(torch.empty(self.in_channels, self.out_channels))
                             if residual_rate > 0 and self.in_channels != self.out_channels else None)
        self.reset_parameters()

    def reset_parameters(self) -> None:
        """The authors' initialization (module docstring)."""
        with torch.no_grad():
            self.basis.normal_()
            self.coefficients.normal_().div_(self.mean_field * self.basis_size)
            self.bias.zero_()
            if self.density is not None:
                self.density.normal_().div_(self.mean_field)
            if self.residual_map is not None:
                self.residual_map.normal_().div_(self.out_channels)

    def _gather(self, x: torch.Tensor) -> torch.Tensor:
        """``(n_out, N, B·C_in)``: the receptive field of every output vertex (zeros where padded)."""
        padded = torch.cat([x.reshape(self.n_in, -1), x.new_zeros(1, x.shape[1] * x.shape[2])])
        return padded[self.neighbors]

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if x.dim() != 3 or x.shape[0] != self.n_in or x.shape[2] != self.in_channels:
            raise ValueError(f"VariantConv expects (n_in={self.n_in}, B, C_in={self.in_channels}), got {tuple(x.shape)}")
        batch = x.shape[1]
        fields = self._gather(x)
        coefficients = self.coefficients * self.mask[:, :, None]
        fused = torch.bmm(coefficients.transpose(1, 2), fields)  # (n_out, M, B·C_in)
        fused = fused.reshape(self.n_out, self.basis_size, batch, self.in_channels).transpose(1, 2)
        out = torch.matmul(fused.reshape(self.n_out, batch, self.basis_size * self.in_channels), self.basis) + self.bias
        if self.activation:
            out = F.elu(out)
        if self.residual_rate == 0:
            return out
        if self.density is None:
            residual = x
        else:
            density = self.density.abs() * self.mask
            density = density / (density.sum(1, keepdim=True) + 1e-8)
            residual = torch.bmm(density[:, None, :], fields).reshape(self.n_out, batch, self.in_channels)
        if self.residual_map is not None:
            residual = torch.matmul(residual, self.residual_map)
        return math.sqrt(1.0 - self.residual_rate) * out + math.sqrt(self.residual_rate) * residual

    def extra_repr(self) -> str:
        return (f"{self.in_channels}, {self.out_channels}, n_in={self.n_in}, n_out={self.n_out}, field={self.field_size}, "
                f"M={self.basis_size}, residual_rate={self.residual_rate}, activation={self.activation}")
