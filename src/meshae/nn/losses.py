"""Losses on point sets that the models share.

:func:`distance_matrix_loss` is the CCLB-AE's reconstruction loss L2 (§5.3.4, [HAGO23]): the mean
squared difference of the pairwise-distance matrices of target and reconstruction. Written by
hand, block by block of rows, because the direct form — two ``torch.cdist`` of ``n × n`` and their
difference under autograd — holds several ``n × n`` matrices at once (at the thesis's 20,000
resampled vertices each is 1.6 GB in float32) and ``cdist``'s backward pass on a CPU is a slow
generic kernel. Here no more than ``block_rows × n`` distances exist at a time; the backward
pass recomputes them instead of storing them (``benchmarks/bench_distance_matrix_loss.py``).
"""

from __future__ import annotations

import torch

__all__ = ["distance_matrix_loss", "pairwise_distance_loss"]

BLOCK_ELEMENTS = 1 << 22  # distances per block (16 MiB in float32)


def distance_matrix_loss(target: torch.Tensor, reconstruction: torch.Tensor, max_vertices: int) -> torch.Tensor:
    """The reconstruction loss L2 of §5.3.4: :func:`pairwise_distance_loss` of ``(B, n, 3)``
    target and reconstruction; meshes with more than ``max_vertices`` vertices are resampled to
    that many first (one random draw of torch's global RNG per batch, the same vertices in both)."""
    n = target.shape[1]
    if n > max_vertices:
        chosen = torch.randperm(n, device=target.device)[:max_vertices]
        target, reconstruction = target[:, chosen], reconstruction[:, chosen]
    return pairwise_distance_loss(target, reconstruction)


def pairwise_distance_loss(target: torch.Tensor, reconstruction: torch.Tensor) -> torch.Tensor:
    """``mean_{b,i,j} (|r_bi - r_bj| - |t_bi - t_bj|)^2`` of point sets ``(B, n, d)``; differentiable
    in both, with the ``n × n`` distance matrices formed ``block_rows`` rows at a time."""
    if target.shape != reconstruction.shape or target.dim() != 3:
        raise ValueError(f"target and reconstruction must both be (B, n, d), got {tuple(target.shape)} "
                         f"and {tuple(reconstruction.shape)}")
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
