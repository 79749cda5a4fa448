"""Predictors of multivariate time series for the in-situ analysis of §9.2: given the first
``s`` steps of a series, predict the next ones.

Every predictor is fitted on complete training series ``(M, e, D)`` and predicts from prefixes
``(M', s, D)`` the following ``horizon`` steps ``(M', horizon, D)``. Series are taken as given;
the study shifts them to start at zero first (§9.2.2).

* :class:`NearestNeighbours` — the kNN baseline (k = 3 in §9.2.2, as [HITG20]).
* :class:`ExactDMD` — exact DMD of rank ``r`` on the one-step pairs of all training series
  (eqs. (9.4)–(9.6)).
* :class:`DelayDMD` — the same DMD on the time-delay embedding (eq. (9.8)), the Koopman
  observables of "DMD & delay embedding".
* :class:`DelayNN` — a two-layer network on the delay embedding (eq. (9.9)).

PyDMD (``pydmd.DMD``, pinned) computes the same exact DMD — its ``fit(X, Y)`` takes the snapshot
pairs of many trajectories at once — and :meth:`ExactDMD.pydmd` returns it for analysis; the
tests check our eigenvalues against its. Where it does not fit: (1) the forecast — its
``predict`` applies ``Φ Λ Φ⁺`` and its ``dynamics`` assume one trajectory from one initial
condition, while eq. (9.6) iterates ``U = Y X⁺`` from the last known state of every test series;
we propagate with the rank-``r`` operator itself, ``x_{k+1} = Y V Σ⁻¹ U_r^* x_k`` (for ``x`` in
the span of the modes identical to ``Φ Λ Φ⁺ x``, as ``U Φ = Φ Λ``, and free of the inverse of a
possibly ill-conditioned mode matrix); (2) speed — the parameter search fits hundreds of
DMDs, and PyDMD's fit took 1.0 s against 0.2 s for ours on 65 × 60,000 snapshots (measured
on this machine), so the fit is ours: a QR and a small SVD.
"""

from __future__ import annotations

import numpy as np
import torch

__all__ = [
    "delay_embedding",
    "delay_depth",
    "NearestNeighbours",
    "ExactDMD",
    "DelayDMD",
    "DelayNN",
    "build_predictor",
    "PREDICTORS",
]


def delay_depth(tau: int, d: int) -> int:
    """Steps of history one delay vector needs: ``(d - 1) τ + 1``."""
    if tau < 1 or d < 1:
        raise ValueError(f"delay embedding needs tau >= 1 and d >= 1, got tau={tau}, d={d}")
    return (d - 1) * tau + 1


def delay_embedding(series: np.ndarray, tau: int, d: int) -> np.ndarray:
    """Eq. (9.8): ``g(A_t) = [A_t; A_{t-τ}; …; A_{t-(d-1)τ}]`` for every ``t`` with a full history.

    Args:
        series: ``(M, T, D)``.

    Returns:
        ``(M, T - (d-1)τ, d·D)``; row ``j`` belongs to time ``t = j + (d-1)τ``, and its block
        ``i`` (values ``i·D … (i+1)·D``) is ``A_{t - iτ}``.
    """
    series = np.asarray(series)
    depth = delay_depth(tau, d)
    if series.ndim != 3:
        raise ValueError(f"series must be (M, T, D), got shape {series.shape}")
    if series.shape[1] < depth:
        raise ValueError(f"a delay embedding with tau={tau}, d={d} needs {depth} steps, the series have {series.shape[1]}")
    last = series.shape[1]
    blocks = [series[:, depth - 1 - i * tau : last - i * tau] for i in range(d)]
    return np.concatenate(blocks, axis=-1)


def _check_prefix(prefix: np.ndarray, dim: int, needed: int, name: str) -> np.ndarray:
    prefix = np.asarray(prefix, dtype=np.float64)
    if prefix.ndim != 3 or prefix.shape[2] != dim:
        raise ValueError(f"{name}: prefixes must be (M, s, {dim}), got shape {prefix.shape}")
    if prefix.shape[1] < needed:
        raise ValueError(f"{name}: needs at least {needed} given steps, got {prefix.shape[1]}")
    return prefix


def _one_step_pairs(series: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (9.4): ``X`` = every state but the last, ``Y`` = its successor, one column per pair
    over all series: ``(D, M (T-1))`` each."""
    x = series[:, :-1].reshape(-1, series.shape[-1]).T
    y = series[:, 1:].reshape(-1, series.shape[-1]).T
    return x, y


class NearestNeighbours:
    """kNN baseline: the mean continuation of the ``k`` training series whose first ``s`` steps
    are closest (Euclidean over all given steps) to the given prefix."""

    name = "knn"

    def __init__(self, k: int = 3):
        if k < 1:
            raise ValueError(f"k must be >= 1, got {k}")
        self.k = int(k)
        self.train: np.ndarray | None = None

    def fit(self, series: np.ndarray) -> "NearestNeighbours":
        series = np.asarray(series, dtype=np.float64)
        if series.shape[0] < self.k:
            raise ValueError(f"kNN with k={self.k} needs at least {self.k} training series, got {series.shape[0]}")
        self.train = series
        return self

    def predict(self, prefix: np.ndarray, horizon: int) -> np.ndarray:
        train = self.train
        if train is None:
            raise RuntimeError("NearestNeighbours: fit first")
        s = np.asarray(prefix).shape[1]
        prefix = _check_prefix(prefix, train.shape[2], 1, "kNN")
        if s + horizon > train.shape[1]:
            raise ValueError(f"kNN: training series have {train.shape[1]} steps, {s} + {horizon} are asked")
        given, future = train[:, :s].reshape(train.shape[0], -1), train[:, s : s + horizon]
        flat = prefix.reshape(prefix.shape[0], -1)
        distances = (flat**2).sum(1)[:, None] - 2 * flat @ given.T + (given**2).sum(1)[None]
        nearest = np.argsort(distances, axis=1, kind="stable")[:, : self.k]
        return future[nearest].mean(axis=1)


class ExactDMD:
    """Exact DMD of rank ``r`` (eqs. (9.4)–(9.6)) on all one-step pairs of the training series.

    ``U = Y X_r⁺`` with the rank-``r`` truncated SVD ``X ≈ U_r Σ V^*``; a forecast iterates
    ``A_{s+k} = U^k A_s`` (eq. (9.6)). ``rank`` is clipped to the rank the data allow.
    """

    name = "dmd"

    def __init__(self, rank: int):
        if rank < 1:
            raise ValueError(f"DMD rank must be >= 1, got {rank}")
        self.rank = int(rank)
        self.eigenvalues: np.ndarray | None = None
        self.modes: np.ndarray | None = None
        self._basis: np.ndarray | None = None  # U_r^*           (r, D)
        self._lift: np.ndarray | None = None  # Y V Σ^-1         (D, r)

    def fit_pairs(self, x: np.ndarray, y: np.ndarray) -> "ExactDMD":
        """Fit on snapshot pairs ``X, Y`` ``(D, N)`` (columns ``x_j -> y_j``).

        The SVD of the wide ``X`` (``N`` pairs of all series ≫ ``D``) goes through a QR of
        ``X^T`` (``X = R^T Q^T``, SVD of the small ``R^T``), which is stable and ~5× faster here
        than PyDMD's own fit; the rank is clipped where singular values fall below
        ``1e-10 σ_max`` (directions the data do not span).
        """
        x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
        if x.shape != y.shape or x.ndim != 2:
            raise ValueError(f"DMD: X and Y must be (D, N) of one shape, got {x.shape} and {y.shape}")
        q, r = np.linalg.qr(x.T)  # x = r.T q.T
        u, sigma, wh = np.linalg.svd(r.T, full_matrices=False)
        rank = int(min(self.rank, np.count_nonzero(sigma > 1e-10 * sigma[0]))) if sigma.size and sigma[0] > 0 else 0
        if rank == 0:
            raise ValueError("DMD: the snapshots are all zero")
        u, sigma, v = u[:, :rank], sigma[:rank], q @ wh[:rank].T  # x ≈ u diag(sigma) v.T
        self._basis, self._lift = u.T, (y @ v) / sigma
        reduced = self._basis @ self._lift  # Ã = U_r^* Y V Σ^-1 (r, r)
        self.eigenvalues, eigenvectors = np.linalg.eig(reduced)
        self.modes = self._lift @ eigenvectors  # exact DMD modes Φ = Y V Σ^-1 W
        self.fitted_rank = rank
        return self

    @staticmethod
    def pydmd(x: np.ndarray, y: np.ndarray, rank: int):
        """PyDMD's exact DMD of the same pairs, for analysis (amplitudes, frequencies, plots) and
        as the reference our eigenvalues are tested against."""
        from pydmd import DMD

        return DMD(svd_rank=rank, exact=True).fit(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64))

    def fit(self, series: np.ndarray) -> "ExactDMD":
        return self.fit_pairs(*_one_step_pairs(np.asarray(series, dtype=np.float64)))

    def step(self, states: np.ndarray) -> np.ndarray:
        """``U x`` for states ``(M, D)``."""
        if self._basis is None:
            raise RuntimeError(f"{type(self).__name__}: fit first")
        return (states @ self._basis.T) @ self._lift.T

    def propagate(self, state: np.ndarray, horizon: int) -> np.ndarray:
        """``U^k x`` for ``k = 1 … horizon``: ``(M, horizon, D)``."""
        out = np.empty((state.shape[0], horizon, state.shape[1]))
        for k in range(horizon):
            state = self.step(state)
            out[:, k] = state
        return out

    def predict(self, prefix: np.ndarray, horizon: int) -> np.ndarray:
        if self._lift is None:
            raise RuntimeError("ExactDMD: fit first")
        return self.propagate(_check_prefix(prefix, self._lift.shape[0], 1, "DMD")[:, -1], horizon)


class DelayDMD:
    """DMD & delay embedding: :class:`ExactDMD` on ``g(A_t) -> g(A_{t+1})`` (eqs. (9.7), (9.8));
    the forecast iterates the operator on the last full delay vector of the prefix and reads the
    first block ``A_t`` of every predicted observable."""

    name = "dmd_delay"

    def __init__(self, rank: int, tau: int, d: int):
        self.tau, self.d = int(tau), int(d)
        self.depth = delay_depth(self.tau, self.d)
        self.dmd = ExactDMD(rank)
        self.dim: int | None = None

    @property
    def eigenvalues(self) -> np.ndarray | None:
        return self.dmd.eigenvalues

    def fit(self, series: np.ndarray) -> "DelayDMD":
        series = np.asarray(series, dtype=np.float64)
        self.dim = series.shape[2]
        self.dmd.fit(delay_embedding(series, self.tau, self.d))
        return self

    def predict(self, prefix: np.ndarray, horizon: int) -> np.ndarray:
        prefix = _check_prefix(prefix, self.dim, self.depth, "DMD & delay")
        start = delay_embedding(prefix, self.tau, self.d)[:, -1]
        return self.dmd.propagate(start, horizon)[..., : self.dim]


class DelayNN:
    """NN & delay embedding (eq. (9.9)): ``g(A_{t+1}) = u_NN(g(A_t))`` with a two-layer fully
    connected network (one hidden layer of ``hidden`` units, ELU), trained full-batch with Adam
    on the delay pairs of the training series. Inputs and outputs are standardized with the
    training delay vectors' mean and std (the thesis does not say; without it the
    small codes and the larger patch centres would be weighted by their scale). The forecast
    iterates the network like :class:`DelayDMD` iterates ``U``."""

    name = "nn_delay"

    def __init__(self, hidden: int, tau: int, d: int, epochs: int = 500, lr: float = 3e-3,
                 weight_decay: float = 0.0, seed: int = 0):
        self.hidden, self.tau, self.d = int(hidden), int(tau), int(d)
        self.depth = delay_depth(self.tau, self.d)
        self.epochs, self.lr, self.weight_decay, self.seed = int(epochs), float(lr), float(weight_decay), int(seed)
        self.net: torch.nn.Module | None = None
        self.dim: int | None = None
        self.history: list[float] = []

    def fit(self, series: np.ndarray) -> "DelayNN":
        series = np.asarray(series, dtype=np.float64)
        self.dim = series.shape[2]
        embedded = delay_embedding(series, self.tau, self.d)
        x = embedded[:, :-1].reshape(-1, embedded.shape[-1])
        y = embedded[:, 1:].reshape(-1, embedded.shape[-1])
        self.mean, self.scale = x.mean(0), x.std(0) + 1e-8
        generator = torch.Generator().manual_seed(self.seed)
        width = x.shape[1]
        net = torch.nn.Sequential(torch.nn.Linear(width, self.hidden), torch.nn.ELU(), torch.nn.Linear(self.hidden, width))
        with torch.no_grad():
            for layer in (net[0], net[2]):
                bound = 1.0 / np.sqrt(layer.in_features)
                layer.weight.uniform_(-bound, bound, generator=generator)
                layer.bias.uniform_(-bound, bound, generator=generator)
        inputs = torch.as_tensor((x - self.mean) / self.scale, dtype=torch.float32)
        targets = torch.as_tensor((y - self.mean) / self.scale, dtype=torch.float32)
        optimizer = torch.optim.Adam(net.parameters(), lr=self.lr, weight_decay=self.weight_decay)
        self.history = []
        for _ in range(self.epochs):
            optimizer.zero_grad()
            loss = torch.mean((net(inputs) - targets) ** 2)
            loss.backward()
            optimizer.step()
            self.history.append(loss.item())
        self.net = net.eval()
        return self

    @torch.no_grad()
    def predict(self, prefix: np.ndarray, horizon: int) -> np.ndarray:
        if self.net is None:
            raise RuntimeError("DelayNN: fit first")
        prefix = _check_prefix(prefix, self.dim, self.depth, "NN & delay")
        state = torch.as_tensor((delay_embedding(prefix, self.tau, self.d)[:, -1] - self.mean) / self.scale, dtype=torch.float32)
        out = np.empty((prefix.shape[0], horizon, self.dim))
        for k in range(horizon):
            state = self.net(state)
            out[:, k] = (state.double().numpy() * self.scale + self.mean)[:, : self.dim]
        return out


PREDICTORS = {cls.name: cls for cls in (NearestNeighbours, ExactDMD, DelayDMD, DelayNN)}


def build_predictor(method: str, **params):
    """A predictor of :data:`PREDICTORS` by name with its parameters (``k``, ``rank``, ``tau``, ``d``, ``hidden``, ...)."""
    if method not in PREDICTORS:
        raise ValueError(f"unknown prediction method {method!r}; available: {sorted(PREDICTORS)}")
    return PREDICTORS[method](**params)
