"""DiffusionNet [SACO22]: the vertex-wise network of the CCLB autoencoder (§5.3.2, Table 5.2).

Sharp, Attaiki, Crane and Ovsjanikov, "DiffusionNet: Discretization Agnostic Learning on
Surfaces" (ACM TOG 2022). One module per concept of the paper:

* :class:`LearnedTimeDiffusion` — heat diffusion for a learned time per channel, in the
  spectral basis ([SACO22], "learned diffusion");
* :class:`SpatialGradientFeatures` — inner products of the tangent gradients with a learned
  complex-linear map of them ([SACO22], "spatial gradient features");
* :class:`MiniMLP` — the pointwise perceptron ([SACO22], "pointwise perceptrons");
* :class:`DiffusionNetBlock` — diffusion, gradient features, MLP on their concatenation with the
  input, residual ([SACO22], the DiffusionNet block);
* :class:`DiffusionNet` — a linear lift, ``N_block`` blocks, a linear output layer.

The thesis uses width 128 and 4 blocks on each side of the autoencoder (Table 5.2):
``DiffusionNet(3, 40)`` has 466,472 parameters and ``DiffusionNet(43, 3)`` 466,819.
Hand-written for this project (there is no DiffusionNet package on PyPI); the operators come
from :func:`meshae.geometry.diffusion_operators.diffusion_operators` (``.to_torch(device)``).

Layout: a batch of ``B`` frames of one mesh ``(B, n, C)`` is held vertex-major ``(n, B, C)``
inside the net, so the spectral and sparse products act on one ``(n, B*C)`` matrix and the
pointwise layers on ``(n*B, C)``, both without copies. On a CPU the sparse gradient product is
a compiled CSR kernel (numba) that forms both components in one pass over the rows, in row
blocks on ``torch.get_num_threads()`` threads, with the precomputed transposes for the backward
pass (elephant, 2 threads: 15 ms for both components against 39 ms for ``torch.sparse.mm`` with
CSR and 2 x 24 ms with COO, ``benchmarks/bench_diffusionnet.py``; autograd's backward of a CSR
product is slower still); on a GPU it is ``torch.sparse.mm``. The inner product of the gradient features has a hand-written
backward pass, and the block's MLP reads ``cat(x, diffused, gradient features)`` without
building it (a chain of ``addmm``).
"""

from __future__ import annotations

import functools
from typing import Callable, Sequence

import torch
from torch import nn
from torch.nn import functional as F

from meshae.geometry.diffusion_operators import TorchDiffusionOperators
from meshae.utils.row_blocks import run_row_blocks

__all__ = [
    "UniformDropout",
    "LearnedTimeDiffusion",
    "SpatialGradientFeatures",
    "MiniMLP",
    "DiffusionNetBlock",
    "DiffusionNet",
    "tangent_gradient",
]

DEFAULT_DROPOUT = 0.5  # the probability that ``dropout=True`` stands for


# ----------------------------------------------------------------------------- tangent gradients

_KERNELS = None


def _kernels():
    """The compiled CSR gradient products (numba; compiled on first use, cached on disk)."""
    global _KERNELS
    if _KERNELS is None:
        from meshae.utils.numba_cache import use_repository_numba_cache

        use_repository_numba_cache()
        import numba

        # no numba.prange: row blocks run in Python threads (meshae.utils.row_blocks)
        jit = numba.njit(fastmath=True, cache=True, nogil=True)

        @jit
        def gradient(indptr, indices, weight_x, weight_y, x, out, start, stop):  # pragma: no cover - compiled
            """``out[i, :, 0] = sum_j Gx_ij x[j]``, ``out[i, :, 1] = sum_j Gy_ij x[j]`` for rows ``start:stop``."""
            for i in range(start, stop):
                target = out[i]
                target[:] = 0
                for p in range(indptr[i], indptr[i + 1]):
                    wx, wy, source = weight_x[p], weight_y[p], x[indices[p]]
                    for b in range(x.shape[1]):
                        for c in range(x.shape[2]):
                            target[b, 0, c] += wx * source[b, c]
                            target[b, 1, c] += wy * source[b, c]

        @jit
        def divergence(indptr, indices, weight_x, weight_y, g, out, start, stop):  # pragma: no cover - compiled
            """The adjoint: ``out[j] = sum_i Gx_ij g[i, :, 0] + Gy_ij g[i, :, 1]`` (CSR of the transposes)."""
            for j in range(start, stop):
                target = out[j]
                target[:] = 0
                for p in range(indptr[j], indptr[j + 1]):
                    wx, wy, source = weight_x[p], weight_y[p], g[indices[p]]
                    for b in range(out.shape[1]):
                        for c in range(out.shape[2]):
                            target[b, c] += wx * source[b, 0, c] + wy * source[b, 1, c]

        _KERNELS = (gradient, divergence)
    return _KERNELS


MIN_ROWS_PER_THREAD = 2048


def _run_kernel(kernel_index: int, matrix_x: torch.Tensor, matrix_y: torch.Tensor, source, out):
    """Run a kernel on ``torch.get_num_threads()`` row blocks, one in this thread."""
    kernel = _kernels()[kernel_index]
    arrays = (
        matrix_x.crow_indices().numpy(), matrix_x.col_indices().numpy(),
        matrix_x.values().numpy(), matrix_y.values().numpy(), source.numpy(), out.numpy(),
    )
    run_row_blocks(kernel, arrays, out.shape[0], MIN_ROWS_PER_THREAD)
    return out


def _use_kernel(tensor: torch.Tensor, use_kernel: bool | None) -> bool:
    return tensor.device.type == "cpu" if use_kernel is None else use_kernel


def _gradient(x: torch.Tensor, ops: TorchDiffusionOperators, use_kernel: bool | None = None) -> torch.Tensor:
    """``(n, B, C) -> (n, B, 2, C)``; the compiled kernel on a CPU, ``torch.sparse.mm`` elsewhere."""
    n, batch, channels = x.shape
    if _use_kernel(x, use_kernel):
        out = torch.empty(n, batch, 2, channels, dtype=x.dtype)
        return _run_kernel(0, ops.grad_x, ops.grad_y, x.contiguous(), out)
    flat = x.reshape(n, batch * channels)
    parts = [torch.sparse.mm(matrix, flat).view(n, batch, channels) for matrix in (ops.grad_x, ops.grad_y)]
    return torch.stack(parts, dim=2)


def _divergence(g: torch.Tensor, ops: TorchDiffusionOperators, use_kernel: bool | None = None) -> torch.Tensor:
    """The adjoint of :func:`_gradient`: ``(n, B, 2, C) -> (n, B, C)``."""
    n, batch, _, channels = g.shape
    if _use_kernel(g, use_kernel):
        out = torch.empty(n, batch, channels, dtype=g.dtype)
        return _run_kernel(1, ops.grad_x_t, ops.grad_y_t, g.contiguous(), out)
    flat = [g[:, :, d].reshape(n, batch * channels) for d in range(2)]
    out = torch.sparse.mm(ops.grad_x_t, flat[0]) + torch.sparse.mm(ops.grad_y_t, flat[1])
    return out.view(n, batch, channels)


class _TangentGradient(torch.autograd.Function):
    """``(n, B, C) -> (n, B, 2, C)``: both gradient components of every channel, in one pass."""

    @staticmethod
    def forward(ctx, x, ops):
        ctx.ops = ops
        return _gradient(x, ops)

    @staticmethod
    def backward(ctx, grad):
        return _divergence(grad, ctx.ops), None


def tangent_gradient(x: torch.Tensor, ops: TorchDiffusionOperators) -> torch.Tensor:
    """``(n, B, C)`` features to their tangent gradients ``(n, B, 2, C)`` (x and y components in
    each vertex's frame, [SACO22] "spatial gradient features"); differentiable in ``x``."""
    if x.dim() != 3 or x.shape[0] != ops.n_vertices:
        raise ValueError(f"x must have shape (n, B, C) with n = {ops.n_vertices}, got {tuple(x.shape)}")
    return _TangentGradient.apply(x, ops)


class _RotatedInnerProduct(torch.autograd.Function):
    """``tanh(Re <g, A g>)`` of ``g = [gx | gy]`` ``(N, 2C)`` and the real form ``W`` ``(2C, 2C)`` of ``A``.

    Hand-fused (one GEMM and two passes forward, two GEMMs and three passes backward, no
    ``(N, 2C)`` temporaries beyond ``g W`` and the two gradients): autograd's version
    materialises the broadcast gradient of the half-sum and adds the two gradients of ``g``.
    """

    @staticmethod
    def forward(ctx, g, mixing):
        channels = g.shape[1] // 2
        mixed = g @ mixing
        out = g[:, :channels] * mixed[:, :channels]
        out.addcmul_(g[:, channels:], mixed[:, channels:]).tanh_()
        ctx.save_for_backward(g, mixing, mixed, out)
        return out

    @staticmethod
    def backward(ctx, grad):
        g, mixing, mixed, out = ctx.saved_tensors
        grad_inner = torch.ops.aten.tanh_backward(grad, out)
        grad_mixed = _times_halves(g, grad_inner)
        grad_g = grad_mixing = None
        if ctx.needs_input_grad[0]:
            grad_g = _times_halves(mixed, grad_inner).addmm_(grad_mixed, mixing.t())
        if ctx.needs_input_grad[1]:
            grad_mixing = g.t() @ grad_mixed
        return grad_g, grad_mixing


def _times_halves(pair: torch.Tensor, factor: torch.Tensor) -> torch.Tensor:
    """``[a | b] * factor -> [a * factor | b * factor]`` for ``(N, 2C)`` and ``(N, C)``."""
    rows, channels = factor.shape
    return (pair.view(rows, 2, channels) * factor.view(rows, 1, channels)).view(rows, 2 * channels)


# ----------------------------------------------------------------------------- the modules


class LearnedTimeDiffusion(nn.Module):
    """Spectral heat diffusion, one learned time ``t_c >= 0`` per channel ([SACO22], "learned diffusion").

    ``x_c <- Phi (exp(-lambda t_c) * (Phi^T M x_c))`` with the first k eigenpairs (truncation to
    the basis, as in the paper). Times start at 0 and are projected back to ``t >= 0`` before
    each forward pass when an optimizer step made one negative (the paper's clamp).
    Input and output ``(n, B, C)``.
    """

    def __init__(self, C_inout: int):
        super().__init__()
        self.C_inout = C_inout
        self.diffusion_time = nn.Parameter(torch.zeros(C_inout))

    def forward(self, x: torch.Tensor, ops: TorchDiffusionOperators) -> torch.Tensor:
        if bool((self.diffusion_time < 0).any()):
            with torch.no_grad():
                self.diffusion_time.clamp_(min=0.0)
        n, batch, channels = x.shape
        coefficients = (ops.evecs_t_mass @ x.reshape(n, batch * channels)).view(ops.k, batch, channels)
        decay = torch.exp(torch.outer(ops.evals, -self.diffusion_time.clamp(min=0.0)))
        diffused = ops.evecs @ (coefficients * decay[:, None, :]).view(ops.k, batch * channels)
        return diffused.view(n, batch, channels)


class SpatialGradientFeatures(nn.Module):
    """``tanh(Re <g, A g>)`` per channel from the tangent gradients ``g`` ([SACO22], "spatial gradient features").

    ``g = grad_x x + i grad_y x`` is a complex number per vertex and channel (in the vertex's
    tangent frame); ``A = A_re + i A_im`` mixes channels (two bias-free ``Linear(C, C)``).
    The inner product does not depend on the choice of tangent frames. Without rotations
    ``A = A_re`` is real. Input ``(n, B, C)``, output ``(n, B, C)``.
    """

    def __init__(self, C_inout: int, with_gradient_rotations: bool = True):
        super().__init__()
        self.C_inout = C_inout
        self.with_gradient_rotations = with_gradient_rotations
        self.A_re = nn.Linear(C_inout, C_inout, bias=False)
        self.A_im = nn.Linear(C_inout, C_inout, bias=False) if with_gradient_rotations else None

    def _mixing(self) -> torch.Tensor:
        """``W`` with ``[gx, gy] @ W = [Re A g, Im A g]``: ``[[A_re^T, A_im^T], [-A_im^T, A_re^T]]``."""
        re = self.A_re.weight.t()
        im = self.A_im.weight.t()
        return torch.cat([torch.cat([re, im], dim=1), torch.cat([-im, re], dim=1)], dim=0)

    def forward(self, x: torch.Tensor, ops: TorchDiffusionOperators) -> torch.Tensor:
        n, batch, channels = x.shape
        gradients = tangent_gradient(x, ops).view(n * batch, 2 * channels)
        if self.with_gradient_rotations:
            features = _RotatedInnerProduct.apply(gradients, self._mixing())
        else:
            mixed = (gradients.view(-1, channels) @ self.A_re.weight.t()).view(n * batch, 2 * channels)
            features = torch.tanh((gradients * mixed).view(n * batch, 2, channels).sum(dim=1))
        return features.view(n, batch, channels)


class UniformDropout(nn.Dropout):
    """``nn.Dropout`` with its mask drawn as ``uniform >= p``: the same distribution, but torch's
    vectorized uniform generator makes forward + backward ~3x faster on a CPU than ``F.dropout``'s
    per-element ``bernoulli_`` mask (5.1 against 16.0 ms on 8,431 × 128 features, 2 threads,
    ``benchmarks/bench_dropout.py``), which had taken an eighth of an unsupervised CCLB-AE step
    (16 masks of ``n × 128`` per step)."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if not self.training or self.p == 0.0:
            return x
        mask = torch.rand_like(x).ge_(self.p).mul_(1.0 / (1.0 - self.p))
        return x.mul_(mask) if self.inplace else x * mask


class MiniMLP(nn.Sequential):
    """Linear layers of ``sizes`` with ``activation`` between them (none after the last) and
    optional dropout before every layer but the first ([SACO22], "pointwise perceptrons").

    ``forward`` also takes a sequence of tensors whose channel counts add up to ``sizes[0]``:
    the first layer then reads their concatenation without building it.
    """

    def __init__(
        self,
        sizes: Sequence[int],
        dropout: float | bool = False,
        activation: Callable[[], nn.Module] = nn.ReLU,
    ):
        sizes = list(sizes)
        if len(sizes) < 2:
            raise ValueError(f"an MLP needs at least input and output sizes, got {sizes}")
        probability = _dropout_probability(dropout)
        layers: list[nn.Module] = []
        for index, (size_in, size_out) in enumerate(zip(sizes[:-1], sizes[1:])):
            if index > 0:
                if probability > 0:
                    layers.append(UniformDropout(probability))
            layers.append(nn.Linear(size_in, size_out))
            if index < len(sizes) - 2:
                layers.append(activation())
        super().__init__(*layers)
        self.sizes = sizes

    def forward(self, x: torch.Tensor | Sequence[torch.Tensor]) -> torch.Tensor:
        if isinstance(x, torch.Tensor):
            return super().forward(x)
        lead = x[0].shape[:-1]
        out = _linear_of_parts(self[0], [part.reshape(-1, part.shape[-1]) for part in x])
        for layer in list(self)[1:]:
            out = layer(out)
        return out.view(*lead, out.shape[-1])


def _linear_of_parts(layer: nn.Linear, parts: Sequence[torch.Tensor]) -> torch.Tensor:
    """``layer(cat(parts, 1))`` of 2-D parts as a chain of ``addmm`` over column blocks of the weight."""
    sizes = [part.shape[1] for part in parts]
    if sum(sizes) != layer.in_features:
        raise ValueError(f"parts with {sizes} channels do not add up to {layer.in_features}")
    weights = torch.split(layer.weight, sizes, dim=1)
    out = F.linear(parts[0], weights[0], layer.bias)
    for part, weight in zip(parts[1:], weights[1:]):
        out = out.addmm_(part, weight.t())  # in place: addmm's backward does not read its input
    return out


def _dropout_probability(dropout: float | bool) -> float:
    probability = DEFAULT_DROPOUT if dropout is True else float(dropout or 0.0)
    if not 0.0 <= probability < 1.0:
        raise ValueError(f"dropout must be a probability in [0, 1) or a bool, got {dropout}")
    return probability


class DiffusionNetBlock(nn.Module):
    """One DiffusionNet block ([SACO22]): ``x + MLP(cat(x, diffuse(x), grad_features(diffuse(x))))``.

    The MLP maps ``3C`` (``2C`` without gradient features) through ``mlp_hidden_dims`` to ``C``.
    Input and output ``(n, B, C)``.
    """

    def __init__(
        self,
        C_width: int,
        mlp_hidden_dims: Sequence[int],
        dropout: float | bool = False,
        with_gradient_features: bool = True,
        with_gradient_rotations: bool = True,
    ):
        super().__init__()
        self.C_width = C_width
        self.diffusion = LearnedTimeDiffusion(C_width)
        self.gradient_features = (
            SpatialGradientFeatures(C_width, with_gradient_rotations) if with_gradient_features else None
        )
        parts = 3 if with_gradient_features else 2
        relu = functools.partial(nn.ReLU, inplace=True)  # on a fresh Linear output: saves a buffer
        self.mlp = MiniMLP([parts * C_width, *mlp_hidden_dims, C_width], dropout=dropout, activation=relu)

    def forward(self, x: torch.Tensor, ops: TorchDiffusionOperators) -> torch.Tensor:
        diffused = self.diffusion(x, ops)
        parts = [x, diffused]
        if self.gradient_features is not None:
            parts.append(self.gradient_features(diffused, ops))
        return x + self.mlp(parts)


class DiffusionNet(nn.Module):
    """DiffusionNet [SACO22]: ``Linear(C_in, C_width)``, ``N_block`` blocks, ``Linear(C_width, C_out)``.

    ``forward(x, ops)`` takes ``x`` of shape ``(n, C_in)`` or ``(B, n, C_in)`` (``B`` frames of
    the mesh whose operators ``ops`` are, see :meth:`DiffusionOperators.to_torch`) and returns
    ``(n, C_out)`` or ``(B, n, C_out)``. ``mlp_hidden_dims`` defaults to ``[C_width, C_width]``
    (the thesis' configuration, Table 5.2); ``dropout`` is a probability or ``True`` (0.5);
    ``last_activation`` is applied to the output if given.
    """

    def __init__(
        self,
        C_in: int,
        C_out: int,
        C_width: int = 128,
        N_block: int = 4,
        mlp_hidden_dims: Sequence[int] | None = None,
        dropout: float | bool = False,
        with_gradient_features: bool = True,
        with_gradient_rotations: bool = True,
        last_activation: Callable[[torch.Tensor], torch.Tensor] | None = None,
    ):
        super().__init__()
        if min(C_in, C_out, C_width, N_block) < 1:
            raise ValueError(
                f"C_in, C_out, C_width and N_block must be >= 1, got {C_in}, {C_out}, {C_width}, {N_block}"
            )
        hidden = [C_width, C_width] if mlp_hidden_dims is None else list(mlp_hidden_dims)
        self.C_in, self.C_out, self.C_width = C_in, C_out, C_width
        self.first_linear = nn.Linear(C_in, C_width)
        self.blocks = nn.ModuleList(
            DiffusionNetBlock(C_width, hidden, dropout, with_gradient_features, with_gradient_rotations)
            for _ in range(N_block)
        )
        self.last_linear = nn.Linear(C_width, C_out)
        self.last_activation = last_activation

    def forward(self, x: torch.Tensor, ops: TorchDiffusionOperators) -> torch.Tensor:
        single = x.dim() == 2
        batch = _check_input(x[None] if single else x, ops, self.C_in)
        n = ops.n_vertices
        h = self.first_linear(batch.transpose(0, 1).reshape(n * batch.shape[0], self.C_in))
        h = h.view(n, batch.shape[0], self.C_width)
        for block in self.blocks:
            h = block(h, ops)
        out = self.last_linear(h).transpose(0, 1)
        if self.last_activation is not None:
            out = self.last_activation(out)
        return out.reshape(n, self.C_out) if single else out.contiguous()


def _check_input(x: torch.Tensor, ops: TorchDiffusionOperators, channels: int) -> torch.Tensor:
    if not isinstance(ops, TorchDiffusionOperators):
        raise TypeError(
            f"ops must be TorchDiffusionOperators (DiffusionOperators.to_torch()), got {type(ops).__name__}"
        )
    if x.dim() != 3 or x.shape[1] != ops.n_vertices or x.shape[2] != channels:
        raise ValueError(
            f"x must have shape (n, {channels}) or (B, n, {channels}) with n = {ops.n_vertices}, got {tuple(x.shape)}"
        )
    if x.device != ops.device:
        raise ValueError(f"x is on {x.device} but the operators on {ops.device}: use operators.to_torch(device)")
    if x.dtype != ops.dtype:
        raise ValueError(f"x is {x.dtype} but the operators are {ops.dtype}: use operators.to_torch(device, dtype)")
    return x
