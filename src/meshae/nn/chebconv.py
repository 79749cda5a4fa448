"""Chebyshev spectral convolution of order ``K`` on a fixed patch graph (§5.2.1, eqs. 5.2–5.5).

``ChebConv_K(x) = Σ_{k=1}^{K} T_k W_k`` with ``T_1 = x``, ``T_2 = L̂ x``, ``T_k = 2 L̂ T_{k-1} - T_{k-2}``
and the scaled normalized Laplacian ``L̂ = 2 L_N / λ_max - I``. As torch_geometric's ``ChebConv``
(the authors' layer) with its defaults — symmetric normalization ``L_N = I - D^{-1/2} A D^{-1/2}``
and ``λ_max = 2`` — this is ``L̂ = -D^{-1/2} A D^{-1/2}`` of the lattice graph of the node set
(:class:`meshae.patches.grid.PatchGrid`), the same for every patch. Parameters:
``K · C_in · C_out`` weights and ``C_out`` biases (Table 5.1: 304 = 6·3·16 + 16).

Because the graph is fixed and small (276 / 78 nodes), the operator is applied to all patches
of a batch at once: the input ``(B, C, n)`` is laid out node-major ``(n, B·C)`` once, every
``L̂`` product acts on that matrix, and the ``K`` terms are mixed by one GEMM:

* ``"auto"`` (default) — ``"sparse"`` on a CPU, ``"dense"`` on a GPU;
* ``"dense"`` — a GEMM with the dense ``n × n`` matrix;
* ``"sparse"`` — ``torch.sparse.mm`` with the COO matrix (7 non-zeros per row);
* ``"stencil"`` — ``L̂ x`` as six weighted neighbour gathers (the lattice has degree ≤ 6);
* ``"pyg"`` — torch_geometric's ``ChebConv`` on the batch as one disconnected graph (what the
  authors do), sharing this module's parameters.

All four give the same outputs (tested). The recursion runs on the input channels when
``C_in <= C_out``, else on the output channels through Clenshaw's recurrence
(``Σ_k T_k(L̂) (x W_k)``), so that the costly operator products always see the smaller channel
count — the decoder's last layer (16 → 3) applies ``L̂`` to 3 channels instead of 16.
``benchmarks/bench_cosma.py`` times the variants against torch_geometric; see
:data:`DEFAULT_CHEB_BACKEND`.

Parameters are named as torch_geometric names them (``lins.k.weight`` of shape ``(C_out, C_in)``,
``bias``), so a torch_geometric ``ChebConv``'s state dict loads into this module. Initialization
is Xavier-uniform with a ``gain`` (the authors use 0.2 inside the encoder/decoder blocks and 1 for
the last layer) and zero bias.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from meshae.patches.grid import PatchGrid

__all__ = ["ChebConv", "scaled_laplacian", "CHEB_BACKENDS", "DEFAULT_CHEB_BACKEND"]

CHEB_BACKENDS = ("auto", "dense", "sparse", "stencil", "pyg")
DEFAULT_CHEB_BACKEND = "auto"
"""``"auto"``: ``"sparse"`` on a CPU (the fastest there in ``benchmarks/bench_cosma.py``, dense within
10-25 %), ``"dense"`` on a GPU (one GEMM)."""


def scaled_laplacian(edges: np.ndarray, n_nodes: int) -> np.ndarray:
    """``L̂ = -D^{-1/2} A D^{-1/2}`` (dense ``(n, n)``) of an undirected graph with ``(E, 2)`` edges:
    torch_geometric's ``2 L_sym / λ_max - I`` with ``λ_max = 2``."""
    adjacency = np.zeros((n_nodes, n_nodes))
    adjacency[edges[:, 0], edges[:, 1]] = 1.0
    adjacency[edges[:, 1], edges[:, 0]] = 1.0
    degree = adjacency.sum(axis=1)
    scale = np.where(degree > 0, 1.0 / np.sqrt(np.maximum(degree, 1e-30)), 0.0)
    return -(scale[:, None] * adjacency * scale[None, :])


class ChebConv(nn.Module):
    """Chebyshev convolution ``(B, C_in, n) → (B, C_out, n)`` on the lattice graph of ``grid``.

    Args:
        in_channels, out_channels: channels.
        K: number of Chebyshev polynomials (filter size; 6 in Table 5.1).
        grid: the node set.
        bias: learnable bias per output channel (torch_geometric's default, Table 5.1's counts).
        backend: one of :data:`CHEB_BACKENDS`.
        gain: Xavier gain of the initialization.
    """

    def __init__(self, in_channels: int, out_channels: int, K: int, grid: PatchGrid, bias: bool = True,
                 backend: str = DEFAULT_CHEB_BACKEND, gain: float = 1.0):
        super().__init__()
        if K < 1:
            raise ValueError(f"ChebConv needs K >= 1, got {K}")
        if backend not in CHEB_BACKENDS:
            raise ValueError(f"ChebConv backend must be one of {CHEB_BACKENDS}, got {backend!r}")
        self.in_channels, self.out_channels, self.K = int(in_channels), int(out_channels), int(K)
        self.backend, self.gain = backend, float(gain)
        self.n_nodes = grid.n_nodes
        self.lins = nn.ModuleList(nn.Linear(in_channels, out_channels, bias=False) for _ in range(K))
        self.bias = nn.Parameter(torch.zeros(out_channels)) if bias else None
        lhat = scaled_laplacian(grid.edges, grid.n_nodes)
        self.register_buffer("lhat", torch.as_tensor(lhat, dtype=torch.float32), persistent=False)
        # stencil: L̂ x = Σ_t w_t ⊙ x[neighbour_t] (node n reads the zero pad)
        neighbours = grid.neighbours
        weights = np.where(neighbours >= 0, lhat[np.arange(grid.n_nodes)[:, None], np.maximum(neighbours, 0)], 0.0)
        self.register_buffer("stencil_index", torch.as_tensor(np.where(neighbours >= 0, neighbours, grid.n_nodes).T,
                                                              dtype=torch.long).contiguous(), persistent=False)
        self.register_buffer("stencil_weight", torch.as_tensor(weights.T, dtype=torch.float32).contiguous(),
                             persistent=False)
        self._sparse: dict = {}
        self._pyg: dict = {}
        self._edges = torch.as_tensor(np.concatenate([grid.edges, grid.edges[:, ::-1]]).T.copy(), dtype=torch.long)
        self.reset_parameters()

    def reset_parameters(self) -> None:
        for lin in self.lins:
            nn.init.xavier_uniform_(lin.weight, gain=self.gain)
        if self.bias is not None:
            nn.init.zeros_(self.bias)

    # ------------------------------------------------------------------ the operator

    def _apply_lhat(self, y: torch.Tensor) -> torch.Tensor:
        """``L̂ y`` for node-major ``y (n, M)`` (all patches and channels in the columns)."""
        backend = self.backend
        if backend == "auto":
            backend = "sparse" if y.device.type == "cpu" else "dense"
        if backend == "dense":
            return torch.matmul(self.lhat.to(y.dtype), y)
        if backend == "sparse":
            key = (y.device, y.dtype)
            if key not in self._sparse:
                self._sparse[key] = self.lhat.to(device=y.device, dtype=y.dtype).to_sparse_coo().coalesce()
            return torch.sparse.mm(self._sparse[key], y)
        padded = torch.nn.functional.pad(y, (0, 0, 0, 1))  # row n reads zero
        weight = self.stencil_weight.to(y.dtype)
        out = padded[self.stencil_index[0]] * weight[0, :, None]
        for tap in range(1, self.stencil_index.shape[0]):
            out = out + padded[self.stencil_index[tap]] * weight[tap, :, None]
        return out

    def _weights(self, dtype) -> torch.Tensor:
        """``(K, C_in, C_out)`` the filter (torch_geometric's ``lins[k].weight`` transposed)."""
        return torch.stack([lin.weight for lin in self.lins]).transpose(1, 2).to(dtype)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if x.shape[-1] != self.n_nodes:
            raise ValueError(f"ChebConv expects {self.n_nodes} nodes in the last dimension, got {x.shape[-1]}")
        if self.backend == "pyg":
            return self._forward_pyg(x)
        batch, n = x.shape[0], self.n_nodes
        weights = self._weights(x.dtype)  # (K, C_in, C_out)
        nodes_first = x.permute(2, 0, 1)  # (n, B, C_in): the operator acts on rows, channels mix on the last dim
        if self.in_channels <= self.out_channels or self.K < 3:
            flat = nodes_first.reshape(n, -1)
            terms = [flat]
            if self.K > 1:
                terms.append(self._apply_lhat(flat))
            for _ in range(2, self.K):
                terms.append(2.0 * self._apply_lhat(terms[-1]) - terms[-2])
            stacked = torch.stack([t.reshape(n, batch, self.in_channels) for t in terms], dim=2)  # (n, B, K, C_in)
            stacked = stacked.reshape(n, batch, self.K * self.in_channels)
            out = torch.matmul(stacked, weights.reshape(self.K * self.in_channels, self.out_channels))
        else:
            # Clenshaw: Σ_k T_k(L̂) y_k with y_k = x W_k, on the (fewer) output channels
            mixed = torch.matmul(nodes_first, weights.permute(1, 0, 2).reshape(self.in_channels, -1))
            y = mixed.reshape(n, batch, self.K, self.out_channels).unbind(dim=2)
            y = [term.reshape(n, -1) for term in y]
            b1, b2 = y[self.K - 1], torch.zeros_like(y[0])
            for k in range(self.K - 2, 0, -1):
                b1, b2 = y[k] + 2.0 * self._apply_lhat(b1) - b2, b1
            out = (y[0] + self._apply_lhat(b1) - b2).reshape(n, batch, self.out_channels)
        if self.bias is not None:
            out = out + self.bias.to(x.dtype)
        return out.permute(1, 2, 0)

    def _forward_pyg(self, x: torch.Tensor) -> torch.Tensor:
        from torch_geometric.nn import ChebConv as PygChebConv

        batch, channels, n = x.shape
        key = (batch, x.device)
        if "module" not in self._pyg:
            module = PygChebConv(self.in_channels, self.out_channels, self.K, bias=self.bias is not None)
            for k, lin in enumerate(module.lins):  # share this module's parameters
                lin.weight = self.lins[k].weight
            if self.bias is not None:
                module.bias = self.bias
            self._pyg["module"] = module
        if key not in self._pyg:
            offsets = torch.arange(batch, device=x.device).repeat_interleave(self._edges.shape[1]) * n
            self._pyg[key] = self._edges.to(x.device).repeat(1, batch) + offsets
        out = self._pyg["module"](x.transpose(1, 2).reshape(batch * n, channels), self._pyg[key])
        return out.reshape(batch, n, self.out_channels).transpose(1, 2)

    def extra_repr(self) -> str:
        return (f"{self.in_channels}, {self.out_channels}, K={self.K}, nodes={self.n_nodes}, backend={self.backend!r}, "
                f"gain={self.gain}")
