"""Losses on point sets that the models share.

:func:`distance_matrix_loss` is the CCLB-AE's reconstruction loss L2 (§5.3.4, [HAGO23]): the mean
squared difference of the pairwise-distance matrices of target and reconstruction. Written by
hand, block by block of rows, because the direct form — two ``torch.cdist`` of ``n × n`` and their
difference under autograd — holds several ``n × n`` matrices at once (at the thesis's 20,000
resampled vertices each is 1.6 GB in float32) and ``cdist``'s backward pass on a CPU is a slow
generic kernel. Here no more than ``block_rows × n`` distances exist at a time; the backward
pass recomputes them instead of storing them (``benchmarks/bench_distance_matrix_loss.py``).
On a CPU a compiled kernel (numba) goes further: one pass over the ``n²`` pairs of 3-D points
forms the loss and both gradients together, from the coordinate differences themselves, with no
distance matrix and no GEMM (the memory-bound passes over ``block_rows × n`` blocks were most of
the block form's time); the gradients wait in the context for the backward pass.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from meshae.utils.row_blocks import run_row_blocks

__all__ = ["distance_matrix_loss", "pairwise_distance_loss"]

BLOCK_ELEMENTS = 1 << 22  # distances per block (16 MiB in float32)
KERNEL_CHUNK = 512  # pairs summed in the input's precision before a float64 running sum
MIN_KERNEL_ROWS = 64  # rows per thread of the compiled kernel, at least


def distance_matrix_loss(target: torch.Tensor, reconstruction: torch.Tensor, max_vertices: int) -> torch.Tensor:
    """The reconstruction loss L2 of §5.3.4: :func:`pairwise_distance_loss` of ``(B, n, 3)``
    target and reconstruction; meshes with more than ``max_vertices`` vertices are resampled to
    that many first (one random draw of torch's global RNG per batch, the same vertices in both)."""
    n = target.shape[1]
    if n > max_vertices:
        chosen = torch.randperm(n, device=target.device)[:max_vertices]
        target, reconstruction = target[:, chosen], reconstruction[:, chosen]
    return pairwise_distance_loss(target, reconstruction)


def pairwise_distance_loss(target: torch.Tensor, reconstruction: torch.Tensor,
                           use_kernel: bool | None = None) -> torch.Tensor:
    """``mean_{b,i,j} (|r_bi - r_bj| - |t_bi - t_bj|)^2`` of point sets ``(B, n, d)``; differentiable
    in both. ``use_kernel``: the compiled pair kernel (CPU, ``d = 3``, float32/64); ``None`` picks it
    wherever it applies, else the ``n × n`` distance matrices are formed ``block_rows`` rows at a time."""
    if target.shape != reconstruction.shape or target.dim() != 3:
        raise ValueError(f"target and reconstruction must both be (B, n, d), got {tuple(target.shape)} "
                         f"and {tuple(reconstruction.shape)}")
    applies = (target.device.type == "cpu" and reconstruction.device.type == "cpu" and target.shape[2] == 3
               and target.dtype == reconstruction.dtype and target.dtype in (torch.float32, torch.float64))
    if use_kernel and not applies:
        raise ValueError("the pair kernel takes float32/float64 CPU point sets of d = 3, got "
                         f"{target.dtype}/{reconstruction.dtype} on {target.device}/{reconstruction.device}, d = {target.shape[2]}")
    if applies if use_kernel is None else use_kernel:
        return _PairKernelLoss.apply(target, reconstruction)
    return _PairwiseDistanceLoss.apply(target, reconstruction)


def _blocks(n: int):
    rows = max(1, min(n, BLOCK_ELEMENTS // max(n, 1)))
    return [(start, min(start + rows, n)) for start in range(0, n, rows)]


def _centred(points: torch.Tensor) -> torch.Tensor:
    """Points moved to their mean: distances do not change, the norm expansion loses less to
    round-off, and the gradient needs no correction (it sums to zero over the points)."""
    return points - points.mean(dim=0)


def _distances(rows: torch.Tensor, points: torch.Tensor, squared_norms: torch.Tensor, start: int) -> torch.Tensor:
    """``|rows_i - points_j|`` ``(m, n)`` by ``|a|^2 + |b|^2 - 2 a·b`` (one GEMM, as ``cdist``'s
    matrix-product path), clamped at 0 before the root."""
    stop = start + rows.shape[0]
    squared = torch.addmm(squared_norms[None, :], rows, points.t(), alpha=-2.0)
    squared += squared_norms[start:stop, None]
    return squared.clamp_(min=0.0).sqrt_()


def _pull(points: torch.Tensor, weights: torch.Tensor, start: int) -> torch.Tensor:
    """``sum_j w_ij (p_i - p_j)`` for the rows ``start:start+m`` of the weights ``(m, n)``."""
    stop = start + weights.shape[0]
    return points[start:stop] * weights.sum(dim=1, keepdim=True) - weights @ points


class _PairwiseDistanceLoss(torch.autograd.Function):
    """Forward: the loss, block by block. Backward: with ``e_ij = d^r_ij - d^t_ij`` the gradient is
    ``dL/dr_k = 4 / (B n^2) sum_j (e_kj / d^r_kj) (r_k - r_j)`` (the matrix is symmetric, so each
    pair counts twice), and alike for the target with ``-e_kj / d^t_kj``; pairs at distance 0
    contribute 0 (the subgradient ``cdist`` takes too). Both passes work on centred copies."""

    @staticmethod
    def forward(ctx, target, reconstruction):
        batch, n, _ = target.shape
        total = target.new_zeros((), dtype=torch.float64)
        for b in range(batch):
            t, r = _centred(target[b]), _centred(reconstruction[b])
            t_norms, r_norms = (t * t).sum(1), (r * r).sum(1)
            for start, stop in _blocks(n):
                error = _distances(r[start:stop], r, r_norms, start) - _distances(t[start:stop], t, t_norms, start)
                total += error.square().sum(dtype=torch.float64)
        ctx.save_for_backward(target, reconstruction)
        return (total / (batch * n * n)).to(target.dtype)

    @staticmethod
    def backward(ctx, grad):
        target, reconstruction = ctx.saved_tensors
        batch, n, _ = target.shape
        want_t, want_r = ctx.needs_input_grad
        grad_t = torch.zeros_like(target) if want_t else None
        grad_r = torch.zeros_like(reconstruction) if want_r else None
        scale = grad * (4.0 / (batch * n * n))
        for b in range(batch):
            t, r = _centred(target[b]), _centred(reconstruction[b])
            t_norms, r_norms = (t * t).sum(1), (r * r).sum(1)
            for start, stop in _blocks(n):
                d_t = _distances(t[start:stop], t, t_norms, start)
                d_r = _distances(r[start:stop], r, r_norms, start)
                error = d_r - d_t
                if want_r:
                    weights = torch.where(d_r > 0, error / d_r, 0.0)
                    grad_r[b, start:stop] = scale * _pull(r, weights, start)
                if want_t:
                    weights = torch.where(d_t > 0, error / d_t, 0.0)
                    grad_t[b, start:stop] = -scale * _pull(t, weights, start)
        return grad_t, grad_r


_PAIR_KERNEL = None


def _pair_kernel():
    """The compiled pair kernel (numba; compiled on first use per dtype, cached on disk)."""
    global _PAIR_KERNEL
    if _PAIR_KERNEL is None:
        from meshae.utils.numba_cache import use_repository_numba_cache

        use_repository_numba_cache()
        import numba

        chunk = KERNEL_CHUNK

        @numba.njit(fastmath=True, cache=True, nogil=True)
        def pair_rows(t, r, grad_t, grad_r, row_loss, start, stop):  # pragma: no cover - compiled
            """Rows ``start:stop``: ``row_loss[i] = sum_j e_ij^2`` with ``e_ij = |r_i - r_j| - |t_i - t_j|``,
            ``grad_r[i] = sum_j e_ij (r_i - r_j) / |r_i - r_j|``, ``grad_t[i] = -sum_j e_ij (t_i - t_j) / |t_i - t_j|``
            (a pair at distance 0 adds 0: its difference vector is 0). Chunks of ``chunk`` pairs are
            summed in the input's precision (so LLVM vectorizes them), the chunks in float64."""
            n = t.shape[0]
            zero = t[0, 0] * 0
            tiny = zero + 1e-30
            for i in range(start, stop):
                t0, t1, t2 = t[i, 0], t[i, 1], t[i, 2]
                r0, r1, r2 = r[i, 0], r[i, 1], r[i, 2]
                loss = 0.0
                gr0 = gr1 = gr2 = gt0 = gt1 = gt2 = 0.0
                for c in range(0, n, chunk):
                    s = a0 = a1 = a2 = b0 = b1 = b2 = zero
                    for j in range(c, min(n, c + chunk)):
                        u0, u1, u2 = t0 - t[j, 0], t1 - t[j, 1], t2 - t[j, 2]
                        v0, v1, v2 = r0 - r[j, 0], r1 - r[j, 1], r2 - r[j, 2]
                        d_t = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
                        d_r = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
                        e = d_r - d_t
                        s += e * e
                        w_r, w_t = e / max(d_r, tiny), e / max(d_t, tiny)
                        a0 += w_r * v0
                        a1 += w_r * v1
                        a2 += w_r * v2
                        b0 += w_t * u0
                        b1 += w_t * u1
                        b2 += w_t * u2
                    loss += s
                    gr0, gr1, gr2 = gr0 + a0, gr1 + a1, gr2 + a2
                    gt0, gt1, gt2 = gt0 + b0, gt1 + b1, gt2 + b2
                row_loss[i] = loss
                grad_r[i, 0], grad_r[i, 1], grad_r[i, 2] = gr0, gr1, gr2
                grad_t[i, 0], grad_t[i, 1], grad_t[i, 2] = -gt0, -gt1, -gt2

        _PAIR_KERNEL = pair_rows
    return _PAIR_KERNEL


class _PairKernelLoss(torch.autograd.Function):
    """The loss of :class:`_PairwiseDistanceLoss` by the compiled pair kernel: the forward pass
    forms the loss and the gradients of the same formula (``4 / (B n^2)`` times the kernel's sums)
    in one pass over the pairs; the backward pass scales them by the incoming gradient."""

    @staticmethod
    def forward(ctx, target, reconstruction):
        batch, n, _ = target.shape
        kernel = _pair_kernel()
        grad_t, grad_r = (torch.empty(target.shape, dtype=target.dtype) for _ in range(2))
        total = 0.0
        for b in range(batch):
            t, r = target[b].detach().contiguous().numpy(), reconstruction[b].detach().contiguous().numpy()
            row_loss = np.empty(n)
            run_row_blocks(kernel, (t, r, grad_t[b].numpy(), grad_r[b].numpy(), row_loss), n, MIN_KERNEL_ROWS)
            total += math.fsum(row_loss)
        scale = 4.0 / (batch * n * n)
        ctx.save_for_backward(grad_t.mul_(scale), grad_r.mul_(scale))
        return target.new_tensor(total / (batch * n * n))

    @staticmethod
    def backward(ctx, grad):
        grad_t, grad_r = ctx.saved_tensors
        want_t, want_r = ctx.needs_input_grad
        return (grad * grad_t if want_t else None), (grad * grad_r if want_r else None)
