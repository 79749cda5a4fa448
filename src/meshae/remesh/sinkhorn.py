"""Debiased Sinkhorn divergence on the CPU: fused, vectorized log-sum-exp kernels (numba).

The OT stage of the remeshing (§6.2.1, "Optimal Transport") minimizes the debiased Sinkhorn
divergence [FSV+19] between samples of the SR and the irregular surface::

    S_ε(α, β) = OT_ε(α, β) - ½ OT_ε(α, α) - ½ OT_ε(β, β),    C(x, y) = ½ ||x - y||²,  ε = blur²

geomloss computes it on the CPU with its tensorized backend, which materializes the ``n × m``
cost matrix and runs each softmin as several full passes of torch operations (the log-sum-exp
alone is ~220 ms for 3,000 × 3,000 points on one core; 9.4 s per forward + backward step).
KeOps, the library's answer, is barely faster on a CPU (issue 11: 8.9 s vs 12.4 s on 5k × 5k).
This module runs the *same* algorithm — geomloss's symmetric ε-scaling loop with its schedule and
the final extrapolation — with one fused kernel per softmin: each row's costs are computed in
a thread-local buffer and reduced with a vectorizable ``exp`` (range reduction to ``2^k · e^r``
and a degree-6 polynomial, relative error ~1e-7, well below float32's sums), ~22 ms per softmin
for 3,000 × 3,000 points on one core. Nothing here exists in a library: geomloss has no
CPU kernel of this kind and POT's log-domain Sinkhorn materializes the matrix too.

The gradient is returned in closed form, ``∇_{x_i} S_ε = a_i (T_αα(x_i) - T_αβ(x_i))``
(the barycentric maps of the two transport plans at the final potentials; the envelope
theorem, the quantity geomloss's autograd through its last extrapolation computes).
"""

from __future__ import annotations

import math

from meshae.utils.numba_cache import use_repository_numba_cache

use_repository_numba_cache()

import numba  # noqa: E402  (after the cache location is set)
import numpy as np  # noqa: E402
import torch  # noqa: E402
from numba import njit, prange  # noqa: E402

__all__ = ["epsilon_schedule", "debiased_sinkhorn", "sinkhorn_divergence", "set_threads"]

_LOG2E = np.float32(1.4426950408889634)
_LN2 = np.float32(0.6931471805599453)


@njit(fastmath=True, inline="always", cache=True)
def _exp_and_max(values, bits, m):
    """Overwrite ``values[:m]`` with the mantissa part of ``exp(values - max)``; ``bits`` gets the
    exponent part (as float32 bit patterns). Returns the max. Split in two so LLVM vectorizes it."""
    top = np.float32(-3.0e38)
    for j in range(m):
        top = max(top, values[j])
    for j in range(m):
        t = max((values[j] - top) * _LOG2E, np.float32(-126.0))
        k = math.floor(t + np.float32(0.5))
        r = (t - k) * _LN2
        values[j] = np.float32(1.0) + r * (np.float32(1.0) + r * (np.float32(0.5) + r * (
            np.float32(1.0 / 6.0) + r * (np.float32(1.0 / 24.0) + r * (np.float32(1.0 / 120.0) + r * np.float32(1.0 / 720.0))))))
        bits[j] = (np.int32(k) + np.int32(127)) << 23
    return top


@njit(fastmath=True, inline="always", cache=True)
def _row_terms(x, i, y_t, h, inverse, values):
    """``values[j] = h[j] - ||x_i - y_j||² / (2 ε)`` for every column ``j``."""
    a0, a1, a2 = x[i, 0], x[i, 1], x[i, 2]
    y0, y1, y2 = y_t[0], y_t[1], y_t[2]
    for j in range(y_t.shape[1]):
        d0, d1, d2 = a0 - y0[j], a1 - y1[j], a2 - y2[j]
        values[j] = h[j] - (d0 * d0 + d1 * d1 + d2 * d2) * inverse


@njit(parallel=True, fastmath=True, cache=True)
def _reduce_rows(x, y_t, h, eps, out, workers, barycentric):
    """Row reductions of ``w_ij ∝ exp(h_j - ||x_i - y_j||² / (2ε))`` (float32; ``y_t`` is ``(3, m)``):
    the softmin ``out[i, 0] = -ε log Σ_j exp(...)``, or with ``barycentric`` the barycentric map
    ``out[i] = Σ_j w_ij y_j / Σ_j w_ij`` of the plan whose row ``i`` is ``w_i`` (``out`` ``(n, 3)``)."""
    n, m = x.shape[0], y_t.shape[1]
    inverse = np.float32(0.5 / eps)
    y0, y1, y2 = y_t[0], y_t[1], y_t[2]
    chunk = (n + workers - 1) // workers
    for worker in prange(workers):
        values = np.empty(m, np.float32)
        bits = np.empty(m, np.int32)
        scale = bits.view(np.float32)
        for i in range(worker * chunk, min(n, (worker + 1) * chunk)):
            _row_terms(x, i, y_t, h, inverse, values)
            top = _exp_and_max(values, bits, m)
            total = np.float32(0.0)
            if barycentric:
                s0, s1, s2 = np.float32(0.0), np.float32(0.0), np.float32(0.0)
                for j in range(m):
                    w = values[j] * scale[j]
                    total += w
                    s0 += w * y0[j]
                    s1 += w * y1[j]
                    s2 += w * y2[j]
                out[i, 0], out[i, 1], out[i, 2] = s0 / total, s1 / total, s2 / total
            else:
                for j in range(m):
                    total += values[j] * scale[j]
                out[i, 0] = -eps * (top + math.log(total))


def set_threads(threads: int | None) -> None:
    """Threads of the kernels (numba's pool), at most the pool's size; ``None`` leaves it."""
    if threads:
        numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))


def epsilon_schedule(diameter: float, blur: float, scaling: float) -> list[float]:
    """geomloss's ε-scaling schedule for p = 2: ``diameter²``, then ×``scaling²`` per step down
    to ``blur²`` (the temperature of the final iterations)."""
    if not 0 < scaling < 1:
        raise ValueError(f"epsilon_schedule: scaling must be in (0, 1), got {scaling}")
    if not blur > 0:
        raise ValueError(f"epsilon_schedule: blur must be positive, got {blur}")
    steps = np.arange(2 * np.log(diameter), 2 * np.log(blur), 2 * np.log(scaling))
    return [diameter**2] + [float(np.exp(e)) for e in steps] + [blur**2]


class _Problem:
    """Points, log-weights and transposed copies of one side of the transport problem."""

    def __init__(self, points: np.ndarray, weights: np.ndarray):
        self.points = np.ascontiguousarray(points, dtype=np.float32)
        self.transposed = np.ascontiguousarray(self.points.T)
        self.weights = np.asarray(weights, dtype=np.float64)
        self.log_weights = np.log(self.weights).astype(np.float32)


def _rows(target: _Problem, source: _Problem, potential: np.ndarray | None, eps: float, barycentric: bool) -> np.ndarray:
    """:func:`_reduce_rows` for the points ``x`` of ``target`` against ``source`` with ``h = log b + g / ε``."""
    h = source.log_weights if potential is None else (source.log_weights + potential / np.float32(eps)).astype(np.float32)
    out = np.empty((len(target.points), 3 if barycentric else 1), np.float32)
    _reduce_rows(target.points, source.transposed, h, np.float32(eps), out, numba.get_num_threads(), barycentric)
    return out if barycentric else out[:, 0]


def _softmin_of(target: _Problem, source: _Problem, potential: np.ndarray | None, eps: float) -> np.ndarray:
    """``-ε log Σ_j b_j exp((g_j - C(x_i, y_j)) / ε)`` for the points ``x`` of ``target``."""
    return _rows(target, source, potential, eps, barycentric=False)


def debiased_sinkhorn(
    x: np.ndarray, y: np.ndarray, a: np.ndarray | None = None, b: np.ndarray | None = None,
    blur: float = 0.01, scaling: float = 0.5,
) -> tuple[float, np.ndarray]:
    """``S_ε(Σ a_i δ_{x_i}, Σ b_j δ_{y_j})`` and its gradient with respect to ``x`` (``(n, 3)``).

    geomloss's ``SamplesLoss("sinkhorn", p=2, blur, scaling, debias=True)`` with its ε-scaling
    (diameter from the bounding box of both clouds), symmetric (averaged) updates and a last
    extrapolation at ``ε = blur²``; weights default to uniform and are normalized.
    """
    x, y = np.asarray(x), np.asarray(y)
    if x.ndim != 2 or y.ndim != 2 or x.shape[1] != 3 or y.shape[1] != 3:
        raise ValueError(f"debiased_sinkhorn: need (n, 3) and (m, 3) points, got {x.shape} and {y.shape}")
    if not (np.isfinite(x).all() and np.isfinite(y).all()):
        raise ValueError("debiased_sinkhorn: points contain NaN or infinite values")
    a = np.full(len(x), 1.0 / len(x)) if a is None else np.asarray(a, dtype=np.float64) / np.sum(a)
    b = np.full(len(y), 1.0 / len(y)) if b is None else np.asarray(b, dtype=np.float64) / np.sum(b)
    alpha, beta = _Problem(x, a), _Problem(y, b)
    both = np.concatenate([x, y])
    diameter = float(np.linalg.norm(both.max(0) - both.min(0)))
    schedule = epsilon_schedule(max(diameter, blur), blur, scaling)

    eps = schedule[0]
    f_ba, g_ab = _softmin_of(alpha, beta, None, eps), _softmin_of(beta, alpha, None, eps)
    f_aa, g_bb = _softmin_of(alpha, alpha, None, eps), _softmin_of(beta, beta, None, eps)
    for eps in schedule:
        ft_ba, gt_ab = _softmin_of(alpha, beta, g_ab, eps), _softmin_of(beta, alpha, f_ba, eps)
        ft_aa, gt_bb = _softmin_of(alpha, alpha, f_aa, eps), _softmin_of(beta, beta, g_bb, eps)
        f_ba, g_ab = 0.5 * (f_ba + ft_ba), 0.5 * (g_ab + gt_ab)
        f_aa, g_bb = 0.5 * (f_aa + ft_aa), 0.5 * (g_bb + gt_bb)
    # last extrapolation (one full update at the final temperature), as geomloss
    f_ba, g_ab = _softmin_of(alpha, beta, g_ab, eps), _softmin_of(beta, alpha, f_ba, eps)
    f_aa, g_bb = _softmin_of(alpha, alpha, f_aa, eps), _softmin_of(beta, beta, g_bb, eps)
    value = float(a @ (f_ba.astype(np.float64) - f_aa) + b @ (g_ab.astype(np.float64) - g_bb))

    to_beta = _rows(alpha, beta, g_ab, eps, barycentric=True)
    to_alpha = _rows(alpha, alpha, f_aa, eps, barycentric=True)
    gradient = a[:, None] * (to_alpha.astype(np.float64) - to_beta)
    return value, gradient


class _SinkhornFunction(torch.autograd.Function):
    @staticmethod
    def forward(ctx, x, y, blur, scaling):
        value, gradient = debiased_sinkhorn(x.detach().cpu().numpy(), y.detach().cpu().numpy(), blur=blur, scaling=scaling)
        ctx.save_for_backward(torch.as_tensor(gradient, dtype=x.dtype, device=x.device))
        return torch.as_tensor(value, dtype=x.dtype, device=x.device)

    @staticmethod
    def backward(ctx, grad_output):
        (gradient,) = ctx.saved_tensors
        return grad_output * gradient, None, None, None


def sinkhorn_divergence(x: torch.Tensor, y: torch.Tensor, blur: float = 0.01, scaling: float = 0.5) -> torch.Tensor:
    """``S_ε`` between uniform measures on ``x`` and ``y`` as a torch scalar, differentiable in
    ``x`` only (``y`` is the fixed target; asking for its gradient is an error)."""
    if y.requires_grad:
        raise ValueError("sinkhorn_divergence: the gradient is implemented for x only; detach y")
    return _SinkhornFunction.apply(x, y, float(blur), float(scaling))
