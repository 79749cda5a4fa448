"""CoMA, the convolutional mesh autoencoder of Ranjan et al. [RBSB18] (§4.2, §8.1; Tables 8.1, 8.2, 8.5).

Chebyshev spectral convolutions [DBV16] on the graph of each level of the mesh sampling hierarchy
(:mod:`.sampling`), down-sampling by 4 per level, a fully connected layer to the latent code and a
mirrored decoder. With the paper's filters ``[16, 16, 16, 32]`` and ``K = 6`` (features
``(n_i, C)`` per mesh)::

    input                    (n_0, 3)
    ChebConv K=6, ELU        (n_0, 16)       304     down-sample -> (n_1, 16)
    ChebConv K=6, ELU        (n_1, 16)     1,552     down-sample -> (n_2, 16)
    ChebConv K=6, ELU        (n_2, 16)     1,552     down-sample -> (n_3, 16)
    ChebConv K=6, ELU        (n_3, 32)     3,104     down-sample -> (n_4, 32)
    FC                       (hr)          32 n_4 hr + hr
    FC                       (n_4, 32)     32 n_4 hr + 32 n_4
    up-sample, ChebConv, ELU (n_3, 32)     6,176
    up-sample, ChebConv, ELU (n_2, 16)     3,088
    up-sample, ChebConv, ELU (n_1, 16)     1,552
    up-sample, ChebConv, ELU (n_0, 16)     1,552
    ChebConv K=6             (n_0, 3)        291

so the parameter count is ``19,171 + 64 n_4 hr + 32 n_4 + hr``: it depends on the mesh only
through the size ``n_4`` of the coarsest level. This reproduces Table 8.1's 192,935 for FAUST
(6,890 vertices -> 1,723, 431, 108, 27 with factors 4; ``hr = 100``) and Table 8.5's 25,901 for SYN
(``hr = 10``, ``n_4 = 10``: factors ``[2, 2, 2, 2]`` on the 153-vertex triangle — factor 4 per
level cannot be applied four times to 153 vertices). The GALLOP horse (8,431 vertices ->
2,108, 527, 132, 33) has 231,527 parameters with ``hr = 100``.

The layer order, ELU, biases, Xavier-uniform initialization with zero biases (of the whole
``(K, C_in, C_out)`` filter, :class:`_ChebyshevTerm`) and the
decoder's mirrored channels are those of the PyTorch CoMA of the Neural3DMM / SpiralNet++ authors
(``sw-gong/coma``: ``Enblock`` = ChebConv -> ELU -> pool, ``Deblock`` = pool -> ChebConv -> ELU, a
last ChebConv without activation; no activation on either FC layer), whose counts match the
thesis's; the original TensorFlow code used biased ReLUs and a bias-free last layer, which gives
other counts. The convolution is torch_geometric's ``ChebConv`` with its defaults — symmetric
normalization and ``λ_max = 2``, i.e. ``L̂ = -D^{-1/2} A D^{-1/2}`` of the level's edge graph — in
a batched form (:class:`MeshChebConv`): the graph is fixed, so features are kept node-major
``(n, B, C)`` through the whole network and every ``L̂`` product is one sparse-dense product for the
whole batch. ``backend="pyg"`` runs torch_geometric's layer on the batch as one disconnected graph
(what the authors do) with the same parameters; ``benchmarks/bench_baselines_epoch.py`` times both.

Where we differ, and why:

* Normalization: the whole mesh to zero mean and unit standard deviation (§8.1), not the
  authors' per-vertex standardization (:class:`.sampling.SampledMeshAutoencoder`).
* Loss and optimizer: the shared loop's Adam on the paper's L1 loss (``model.loss: l1``; MSE, eq.
  (2.3), with ``mse``); the paper trains with SGD with momentum 0.9 (PyTorch port: Adam, no weight
  decay), learning rate 8e-3 decayed by 0.99 per epoch, batch 16, 300 epochs. The thesis says
  nothing of its baseline optimizers. On the GALLOP horse (seed 0, mean shape 108.7) a constant
  8e-3 does not converge (test RecErr 76.8 after 100 epochs, MSE), the paper's schedule — 8e-3 ×
  0.99 per epoch, 300 epochs — gives 12.4, a constant 1e-3 7.57 after 300 epochs with MSE and 6.16
  with L1 (thesis 3.2 ± 0.3). With 34 training frames per animal batch 16 is 3 Adam steps per epoch;
  batch 4 gives 9, and 4.12 ± 0.42 against 6.87 ± 0.56 over 3 seeds, so ``conf/model/coma.yaml``
  trains at a constant 1e-3, batch 4, 300 epochs (``coma_batch16``: the paper's batch).
* Initialization: the whole ``(K, C_in, C_out)`` filter Xavier-uniform as the port does (a
  bound ``sqrt(6 / (C_in C_out + K C_out))``). torch_geometric's own per-term Glorot bound is
  about three times larger; with it, 500 steps on bent SYN triangles ended above the mean
  shape's error.
* The sampling hierarchy comes from libigl's QEM decimation rather than psbody's
  (:mod:`.sampling`), with the same vertex counts.
"""

from __future__ import annotations

import math
import warnings
from typing import Any, Mapping, Sequence

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from meshae.models.base import register_model
from meshae.models.baselines.sampling import MeshHierarchy, Resampling, SampledMeshAutoencoder, mesh_edges

__all__ = ["CoMA", "MeshChebConv", "scaled_mesh_laplacian", "COMA_BACKENDS"]

COMA_BACKENDS = ("sparse", "pyg")


def scaled_mesh_laplacian(edges: np.ndarray, n_vertices: int) -> torch.Tensor:
    """``L̂ = -D^{-1/2} A D^{-1/2}`` (sparse COO, float32) of an undirected graph with ``(E, 2)``
    edges: torch_geometric's ``2 L_sym / λ_max - I`` with ``λ_max = 2`` (isolated vertices: zero rows)."""
    edges = np.asarray(edges, dtype=np.int64)
    rows = np.concatenate([edges[:, 0], edges[:, 1]])
    cols = np.concatenate([edges[:, 1], edges[:, 0]])
    degree = np.bincount(rows, minlength=n_vertices).astype(np.float64)
    scale = np.where(degree > 0, 1.0 / np.sqrt(np.maximum(degree, 1.0)), 0.0)
    values = -scale[rows] * scale[cols]
    return torch.sparse_coo_tensor(torch.as_tensor(np.stack([rows, cols])), torch.as_tensor(values, dtype=torch.float32),
                                   (n_vertices, n_vertices), check_invariants=True).coalesce()


class _SymmetricSparseProduct(torch.autograd.Function):
    """``L̂ y`` for a symmetric sparse ``L̂`` (no gradient) and dense ``y``: the backward pass is
    ``L̂ g`` again, where ``torch.sparse.mm``'s own backward transposes ``L̂`` on every call
    (about 1.5x slower for a training step on the horse)."""

    @staticmethod
    def forward(ctx, lhat: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
        ctx.lhat = lhat
        return torch.sparse.mm(lhat, y)

    @staticmethod
    def backward(ctx, grad: torch.Tensor):
        return None, torch.sparse.mm(ctx.lhat, grad)


class _XavierLinear(nn.Linear):
    """``nn.Linear`` with Xavier-uniform weight and zero bias (``sw-gong/coma``'s initialization;
    a subclass, so that the shared loop's per-module ``reset_parameters`` keeps it)."""

    def reset_parameters(self) -> None:
        nn.init.xavier_uniform_(self.weight)
        if self.bias is not None:
            nn.init.zeros_(self.bias)


class _ChebyshevTerm(nn.Linear):
    """The weight ``W_k (C_out, C_in)`` of one Chebyshev term, initialized as ``sw-gong/coma`` does:
    ``xavier_uniform_`` on the whole ``(K, C_in, C_out)`` filter, whose fans torch takes as
    ``C_in · C_out`` and ``K · C_out`` — a bound ``sqrt(6 / (C_in C_out + K C_out))``, several times
    smaller than a per-term Xavier bound (with which the sum of K terms starts too large)."""

    def __init__(self, in_features: int, out_features: int, K: int):
        self.K = int(K)
        super().__init__(in_features, out_features, bias=False)

    def reset_parameters(self) -> None:
        bound = math.sqrt(6.0 / (self.in_features * self.out_features + self.K * self.out_features))
        nn.init.uniform_(self.weight, -bound, bound)


class MeshChebConv(nn.Module):
    """Chebyshev convolution ``Σ_{k<K} T_k(L̂) X W_k + b`` on node-major features ``(n, B, C_in) → (n, B, C_out)``.

    ``T_0 = X``, ``T_1 = L̂ X``, ``T_k = 2 L̂ T_{k-1} - T_{k-2}``. When ``C_in > C_out`` the sum is
    evaluated by Clenshaw's recurrence on ``X W_k`` (``Σ_k T_k(L̂) (X W_k)``), so that the sparse
    products always see the smaller channel count (the last layer, 16 → 3, applies ``L̂`` to 3
    channels). Parameters as torch_geometric names them (``lins.k.weight (C_out, C_in)``,
    ``bias``): ``K · C_in · C_out + C_out``.

    Args:
        in_channels, out_channels: channels.
        K: number of Chebyshev polynomials (6 in [RBSB18]).
        backend: ``"sparse"`` (``torch.sparse.mm`` with the level's ``L̂``, whole batch at once) or
            ``"pyg"`` (torch_geometric's ``ChebConv`` on the batch as one disconnected graph,
            sharing these parameters; needs :meth:`forward`'s ``edges``).
    """

    def __init__(self, in_channels: int, out_channels: int, K: int, backend: str = "sparse"):
        super().__init__()
        if K < 1:
            raise ValueError(f"ChebConv needs K >= 1, got {K}")
        if backend not in COMA_BACKENDS:
            raise ValueError(f"ChebConv backend must be one of {COMA_BACKENDS}, got {backend!r}")
        self.in_channels, self.out_channels, self.K, self.backend = int(in_channels), int(out_channels), int(K), backend
        self.lins = nn.ModuleList(_ChebyshevTerm(self.in_channels, self.out_channels, self.K) for _ in range(self.K))
        self.bias = nn.Parameter(torch.zeros(self.out_channels))
        self._pyg: dict[Any, Any] = {}
        self.reset_parameters()

    def reset_parameters(self) -> None:
        """Xavier-uniform filter, zero bias (``sw-gong/coma``'s ``Enblock.reset_parameters``; :class:`_ChebyshevTerm`)."""
        for lin in self.lins:
            lin.reset_parameters()
        nn.init.zeros_(self.bias)

    def forward(self, x: torch.Tensor, lhat: torch.Tensor, edges: torch.Tensor | None = None) -> torch.Tensor:
        if self.backend == "pyg":
            return self._forward_pyg(x, edges)
        n, batch, _ = x.shape
        weights = torch.stack([lin.weight for lin in self.lins]).transpose(1, 2)  # (K, C_in, C_out)
        lhat = lhat.to(x.dtype)

        def apply(y: torch.Tensor) -> torch.Tensor:  # L̂ y for y (n, M)
            return _SymmetricSparseProduct.apply(lhat, y)

        if self.in_channels <= self.out_channels or self.K < 3:
            flat = x.reshape(n, -1)
            terms = [flat]
            if self.K > 1:
                terms.append(apply(flat))
            for _ in range(2, self.K):
                terms.append(2.0 * apply(terms[-1]) - terms[-2])
            stacked = torch.stack([t.reshape(n, batch, self.in_channels) for t in terms], dim=2)
            out = torch.matmul(stacked.reshape(n, batch, self.K * self.in_channels),
                               weights.reshape(self.K * self.in_channels, self.out_channels))
        else:  # Clenshaw on the output channels
            mixed = torch.matmul(x, weights.permute(1, 0, 2).reshape(self.in_channels, -1))  # (n, B, K C_out)
            y = [term.reshape(n, -1) for term in mixed.reshape(n, batch, self.K, self.out_channels).unbind(dim=2)]
            b1, b2 = y[self.K - 1], torch.zeros_like(y[0])
            for k in range(self.K - 2, 0, -1):
                b1, b2 = y[k] + 2.0 * apply(b1) - b2, b1
            out = (y[0] + apply(b1) - b2).reshape(n, batch, self.out_channels)
        return out + self.bias

    def _forward_pyg(self, x: torch.Tensor, edges: torch.Tensor | None) -> torch.Tensor:
        from torch_geometric.nn import ChebConv as PygChebConv

        if edges is None:
            raise ValueError("the pyg backend needs the level's edges")
        n, batch, channels = x.shape
        if "module" not in self._pyg:
            module = PygChebConv(self.in_channels, self.out_channels, self.K)
            for k, lin in enumerate(module.lins):  # share this module's parameters
                lin.weight = self.lins[k].weight
            module.bias = self.bias
            self._pyg["module"] = module
        key = (batch, n, x.device)
        if key not in self._pyg:
            directed = torch.cat([edges, edges.flip(0)], dim=1)
            offsets = torch.arange(batch, device=x.device).repeat_interleave(directed.shape[1]) * n
            self._pyg[key] = directed.repeat(1, batch) + offsets
        out = self._pyg["module"](x.transpose(0, 1).reshape(batch * n, channels), self._pyg[key])
        return out.reshape(batch, n, self.out_channels).transpose(0, 1)

    def extra_repr(self) -> str:
        return f"{self.in_channels}, {self.out_channels}, K={self.K}, backend={self.backend!r}"


class _Graphs(nn.Module):
    """The scaled Laplacian (and edges, for the pyg backend) of every convolved level, as buffers.

    ``L̂`` is held in CSR, not COO: ``torch.sparse.mm`` with a CSR matrix is 1.4-1.7x faster for two
    Chebyshev layers' forward + backward on the horse at batch 4, 1.1x at batch 16, one CPU thread
    (the narrower the dense factor, the larger the gain; ``tests/models/test_baselines.py`` checks that
    both layouts and torch_geometric agree)."""

    def __init__(self, hierarchy: MeshHierarchy, levels: int):
        super().__init__()
        self.levels = levels
        for level in range(levels):
            edges = mesh_edges(hierarchy.faces[level])
            with warnings.catch_warnings():  # torch's one-time "CSR support is in beta" notice
                warnings.filterwarnings("ignore", "Sparse CSR tensor support is in beta", UserWarning)
                lhat = scaled_mesh_laplacian(edges, hierarchy.sizes[level]).to_sparse_csr()
            self.register_buffer(f"lhat_{level}", lhat, persistent=False)
            self.register_buffer(f"edges_{level}", torch.as_tensor(edges.T.copy()), persistent=False)

    def lhat(self, level: int) -> torch.Tensor:
        return getattr(self, f"lhat_{level}")

    def edges(self, level: int) -> torch.Tensor:
        return getattr(self, f"edges_{level}")


class _CoMANetwork(nn.Module):
    """The layers of one CoMA (see the module docstring) for one sampling hierarchy."""

    def __init__(self, hierarchy: MeshHierarchy, channels: Sequence[int], K: int, latent_dim: int, backend: str):
        super().__init__()
        levels = hierarchy.n_levels
        self.n_coarse, self.coarse_channels = hierarchy.sizes[-1], channels[-1]
        self.graphs = _Graphs(hierarchy, levels)
        self.down = nn.ModuleList(Resampling(hierarchy.kept[i][:, None], None, dim=0) for i in range(levels))
        self.up = nn.ModuleList(Resampling(hierarchy.up_index[i], hierarchy.up_weight[i], dim=0) for i in range(levels))
        widths = [3, *channels]
        self.encoder = nn.ModuleList(MeshChebConv(widths[i], widths[i + 1], K, backend) for i in range(levels))
        self.to_latent = _XavierLinear(self.n_coarse * channels[-1], latent_dim)
        self.from_latent = _XavierLinear(latent_dim, self.n_coarse * channels[-1])
        # decoder widths mirrored: [32, 32, 16, 16, 16] for channels [16, 16, 16, 32]
        decoder_widths = [channels[-1], *reversed(channels)]
        self.decoder = nn.ModuleList(MeshChebConv(decoder_widths[i], decoder_widths[i + 1], K, backend)
                                     for i in range(levels))
        self.output = MeshChebConv(channels[0], 3, K, backend)

    def encode(self, inputs: torch.Tensor) -> torch.Tensor:
        x = inputs.transpose(0, 1)  # node-major (n, B, 3)
        for level, conv in enumerate(self.encoder):
            x = F.elu(conv(x, self.graphs.lhat(level), self.graphs.edges(level)))
            x = self.down[level](x)
        return self.to_latent(x.transpose(0, 1).reshape(inputs.shape[0], -1))

    def decode(self, latent: torch.Tensor) -> torch.Tensor:
        x = self.from_latent(latent).reshape(latent.shape[0], self.n_coarse, self.coarse_channels).transpose(0, 1)
        levels = len(self.decoder)
        for step, conv in enumerate(self.decoder):
            level = levels - 1 - step
            x = self.up[level](x)
            x = F.elu(conv(x, self.graphs.lhat(level), self.graphs.edges(level)))
        x = self.output(x, self.graphs.lhat(0), self.graphs.edges(0))
        return x.transpose(0, 1)


@register_model("coma")
class CoMA(SampledMeshAutoencoder):
    """CoMA [RBSB18] for one connectivity (module docstring); the network exists once the model
    knows its mesh (``add_connectivity``).

    Args:
        n_vertices: ``n`` of the connectivity.
        latent_dim: ``hr`` (Table 8.1: 100 for GALLOP and FAUST; Table 8.5: 10 for SYN).
        channels: encoder filters per level (``[16, 16, 16, 32]``); the decoder mirrors them.
        K: Chebyshev polynomials per convolution (6).
        downsampling_factors: decimation factor per level, one per entry of ``channels`` (``[4, 4, 4, 4]``).
        backend: ``"sparse"`` or ``"pyg"`` (:class:`MeshChebConv`; same function and parameters).
        loss: ``"mse"`` (eq. 2.3, default) or ``"l1"`` (the papers' loss; :meth:`MeshAutoencoder.loss`).
    """

    def __init__(self, n_vertices: int, latent_dim: int, channels: Sequence[int] = (16, 16, 16, 32), K: int = 6,
                 downsampling_factors: Sequence[float] = (4, 4, 4, 4), backend: str = "sparse", loss: str = "mse"):
        super().__init__(n_vertices, latent_dim, downsampling_factors)
        self.set_loss_kind(loss)
        channels = [int(c) for c in channels]
        if len(channels) != len(self.downsampling_factors):
            raise ValueError(f"CoMA convolves once per level: channels {channels} needs one entry per downsampling "
                             f"factor {list(self.downsampling_factors)}")
        if any(c < 1 for c in channels):
            raise ValueError(f"channels must be positive, got {channels}")
        if K < 1:
            raise ValueError(f"K must be at least 1, got {K}")
        if backend not in COMA_BACKENDS:
            raise ValueError(f"backend must be one of {COMA_BACKENDS}, got {backend!r}")
        self.channels, self.K, self.backend = channels, int(K), backend
        self.network: _CoMANetwork | None = None

    def build_network(self, hierarchy: MeshHierarchy, restored: Mapping[str, Any]) -> None:
        self.network = _CoMANetwork(hierarchy, self.channels, self.K, self.latent_dim, self.backend)
