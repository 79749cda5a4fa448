"""Fixed linear maps on patch node sets as torch modules: pooling, unpooling, gathers (§5.2.1).

Features on a patch level are ``(B, C, n)`` tensors (``B`` patches, ``C`` channels, ``n`` nodes of a
:class:`meshae.patches.grid.PatchGrid`), the layout of Table 5.1's ``(•, C, n)``.
"""

from __future__ import annotations

import torch
from torch import nn

from meshae.patches.grid import LinearMap, PatchHierarchy

__all__ = ["NodeMap", "PatchPool", "PatchUnpool"]


class NodeMap(nn.Module):
    """``out[..., k] = Σ_t weight[k, t] · x[..., index[k, t]]`` for a fixed :class:`LinearMap`.

    ``mode="dense"`` multiplies by the ``(n_in, n_out)`` matrix (one GEMM; the maps of a patch
    hierarchy are at most 276 × 78), ``mode="taps"`` applies the table tap by tap (one gather of
    ``(B, C, n_out)`` per column, no ``(B, C, n_out, T)`` intermediate). Same results; dense is
    the faster on CPU (``benchmarks/bench_cosma.py``).
    """

    def __init__(self, linear_map: LinearMap, mode: str = "dense"):
        super().__init__()
        if mode not in ("dense", "taps"):
            raise ValueError(f"NodeMap mode must be 'dense' or 'taps', got {mode!r}")
        self.mode = mode
        self.register_buffer("matrix", torch.as_tensor(linear_map.dense().T, dtype=torch.float32).contiguous(),
                             persistent=False)
        self.n_in, self.n_out = int(linear_map.n_in), int(linear_map.n_out)
        index = torch.as_tensor(linear_map.index, dtype=torch.long)
        weight = torch.as_tensor(linear_map.weight, dtype=torch.float32)
        used = (weight != 0).any(dim=0)
        self.register_buffer("index", index[:, used].T.contiguous(), persistent=False)  # (T, n_out)
        self.register_buffer("weight", weight[:, used].T.contiguous(), persistent=False)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if x.shape[-1] != self.n_in:
            raise ValueError(f"{type(self).__name__}: expected {self.n_in} nodes in the last dimension, got {x.shape[-1]}")
        if self.mode == "dense":
            return torch.matmul(x, self.matrix.to(x.dtype))
        weight = self.weight.to(x.dtype)
        out = x[..., self.index[0]] * weight[0]
        for tap in range(1, self.index.shape[0]):
            out = out + x[..., self.index[tap]] * weight[tap]
        return out

    def extra_repr(self) -> str:
        return f"{self.n_in} -> {self.n_out} nodes, {self.index.shape[0]} taps, mode={self.mode!r}"


class PatchPool(NodeMap):
    """Average pooling of eq. (5.6) from level ``l`` to ``l + 1`` of a :class:`PatchHierarchy` (276 → 78 → 15)."""

    def __init__(self, hierarchy: PatchHierarchy, level: int, mode: str = "dense"):
        super().__init__(hierarchy.pooling[level], mode)


class PatchUnpool(NodeMap):
    """Unpooling (one midpoint subdivision) from level ``l + 1`` back to ``l`` of a :class:`PatchHierarchy`."""

    def __init__(self, hierarchy: PatchHierarchy, level: int, mode: str = "dense"):
        super().__init__(hierarchy.unpooling[level], mode)
