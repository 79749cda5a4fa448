"""Time-series prediction in a joint embedding (§9.2, Table 9.5, Fig. 9.5).

Every simulation of a crash collection (TRUCK in the thesis; BEAMS here) is a sequence of
collections: at every time step one mesh per component. A trained collection model maps each
mesh to its state in the embedding space (:meth:`MeshAutoencoder.features`): the hidden
representation and whatever decoding needs besides it. Given the first ``s`` of ``e`` steps of a
test simulation, a predictor of :mod:`meshae.dynamics` continues the states, the model decodes
them, and RecErr (eq. (8.1)) is measured against the true meshes (eq. (9.10)) and against the
model's reconstructions of the true meshes (eq. (9.11)).

Steps, each a plain function:

1. :func:`encode_series` — states ``(S, e, U, D)`` per component: ``S`` simulations, the first
   ``e`` steps, ``U`` units of ``D`` values. A *unit* is what lives in the common space: the whole
   shape for a global code (the CCLB-AE's ``k2 · F``, eq. (9.3)), one patch for a patch model
   (CoSMA, patch PCA), whose common space across connectivities is the patch space
   (its code ``hr_p`` and its centre).
2. :func:`unit_series` — the series of all units of the chosen components and simulations,
   each shifted to start at zero (§9.2.2: "we translate every time series by -A_{i,t_1}").
3. :func:`choose_parameters` — the small search over ``(r, τ, d, r_NN)`` on the training
   simulations only (a part of them held out by simulation), scored by the squared error of
   the predicted states.
4. :func:`predict_states` — "joint": one predictor for the units of all components (§9.2.2: "the
   approaches handle the six different components together"); "separate": one per component
   (the last rows of Table 9.5).
5. :func:`score_predictions` — decode, carry SR meshes back to the irregular ones, RecErr per
   component, simulation and predicted step.

A per-connectivity model (PCA, the FC-AE) has one space per component: it runs the "separate"
predictors only.
"""

from __future__ import annotations

import itertools
import logging
import time
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
import pandas as pd
import torch

from meshae.dynamics import build_predictor, delay_depth
from meshae.geometry.metrics import reconstruction_error
from meshae.models.base import MeshAutoencoder
from meshae.studies.reconstruction import CollectionMember
from meshae.training.bundle import TrainedModels
from meshae.training.loop import resolve_device

__all__ = [
    "SeriesSet",
    "TimeseriesSettings",
    "simulation_frames",
    "split_simulations",
    "encode_series",
    "unit_series",
    "choose_parameters",
    "predict_states",
    "score_predictions",
    "run_study",
    "summarize_predictions",
    "METHOD_LABELS",
]

log = logging.getLogger("meshae.timeseries")

METHOD_LABELS = {"model": "Reconstruction (model)", "knn": "kNN", "dmd": "DMD", "dmd_delay": "DMD & delay embedding",
                 "nn_delay": "NN & delay embedding"}


@dataclass
class TimeseriesSettings:
    """The study's settings (``conf`` key ``timeseries``, :class:`meshae.run.schema.TimeseriesConfig`)."""

    n_steps: int = 29
    inputs: Sequence[int] = (10, 12)
    k: int = 3
    methods: Sequence[str] = ("knn", "dmd", "dmd_delay", "nn_delay")
    separate: Sequence[str] = ("dmd_delay",)
    rank: Sequence[int] = (5, 10, 20, 40, 80, 120)
    tau: Sequence[int] = (1, 2, 3)
    d: Sequence[int] = (2, 3, 4, 5)
    hidden: Sequence[int] = (50, 100, 130)
    validation_fraction: float = 0.3
    nn_epochs: int = 500
    nn_lr: float = 3e-3
    nn_weight_decay: float = 0.0
    nn_seeds: Sequence[int] = (0, 1, 2)


@dataclass
class SeriesSet:
    """States of every (component, simulation) over the first ``e`` steps.

    Attributes:
        states: ``{component: (S, e, U_c, D)}`` float64.
        simulations: the ``S`` simulation ids (rows of every array).
        frames: ``{component: (S, e)}`` indices of the frames in the component's sequence.
    """

    states: dict[str, np.ndarray]
    simulations: np.ndarray
    frames: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def components(self) -> list[str]:
        return list(self.states)

    def rows(self, simulations: Sequence[int]) -> np.ndarray:
        """Row indices of the given simulation ids."""
        lookup = {int(sim): row for row, sim in enumerate(self.simulations)}
        missing = [int(sim) for sim in simulations if int(sim) not in lookup]
        if missing:
            raise ValueError(f"simulations {missing} are not in the series (have {self.simulations.tolist()})")
        return np.asarray([lookup[int(sim)] for sim in simulations], dtype=np.int64)


def simulation_frames(member: CollectionMember, n_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """``(simulation ids (S,), frame indices (S, n_steps))`` of a sequence whose frames carry the
    per-frame attributes ``simulation`` and ``timestep`` (BEAMS, TRUCK-like collections)."""
    attributes = member.sequence.attributes
    absent = [key for key in ("simulation", "timestep") if key not in attributes]
    if absent:
        raise ValueError(f"sequence {member.name!r} has no per-frame attributes {absent}: the time-series study needs "
                         "frames labelled by simulation and time step")
    simulation, timestep = np.asarray(attributes["simulation"]), np.asarray(attributes["timestep"])
    sims = np.unique(simulation)
    frames = np.full((sims.size, n_steps), -1, dtype=np.int64)
    for row, sim in enumerate(sims):
        mine = np.flatnonzero(simulation == sim)
        steps = timestep[mine]
        keep = steps < n_steps
        frames[row, steps[keep]] = mine[keep]
    if (frames < 0).any():
        row = int(np.flatnonzero((frames < 0).any(1))[0])
        raise ValueError(f"sequence {member.name!r}: simulation {sims[row]} lacks some of the first {n_steps} time steps")
    return sims, frames


def split_simulations(member: CollectionMember) -> tuple[list[int], list[int]]:
    """``(train, test)`` simulation ids: the simulations with frames in the model's training split
    are the predictors' training simulations too (§9.2.2: "the same 30% of the simulations ...
    as for training the CCLB-autoencoder"); the others are predicted."""
    simulation = np.asarray(member.sequence.attributes["simulation"])
    train = sorted({int(s) for s in simulation[member.sequence.indices("train")]})
    test = sorted(set(int(s) for s in np.unique(simulation)) - set(train))
    if not train or not test:
        raise ValueError(f"sequence {member.name!r}: needs training and entirely unseen test simulations, got "
                         f"{len(train)} and {len(test)}")
    return train, test


@torch.no_grad()
def encode_series(models: TrainedModels, members: Sequence[CollectionMember], n_steps: int,
                  batch_size: int = 64, device: str = "auto") -> SeriesSet:
    """Step 1: the states of the first ``n_steps`` steps of every simulation of every member."""
    target = resolve_device(device)
    states, frames, simulations = {}, {}, None
    for member in members:
        model = models.model_for(member.name)
        model.to(target).eval()
        if not model.per_connectivity and member.name not in model.connectivities:
            model.add_connectivity(member.connectivity(model.input_kind))
        sims, index = simulation_frames(member, n_steps)
        if simulations is not None and not np.array_equal(sims, simulations):
            raise ValueError(f"sequence {member.name!r} has simulations {sims.tolist()}, the others {simulations.tolist()}")
        simulations = sims
        inputs = member.inputs(model.input_kind)[index.reshape(-1)]
        out = [model.features(torch.as_tensor(inputs[i : i + batch_size], device=target), member.name).double().cpu()
               for i in range(0, inputs.shape[0], batch_size)]
        values = torch.cat(out).numpy()
        states[member.name] = values.reshape(*index.shape, *values.shape[1:])
        frames[member.name] = index
    return SeriesSet(states, simulations, frames)


def unit_series(series: SeriesSet, simulations: Sequence[int], components: Sequence[str] | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
    """Step 2: ``(shifted (M, e, D), start (M, 1, D))`` for every unit of the components (default
    all) in the simulations, ordered component, simulation, unit; ``shifted = series - start``."""
    rows = series.rows(simulations)
    blocks = []
    for name in components or series.components:
        states = series.states[name][rows]  # (S', e, U, D)
        blocks.append(states.transpose(0, 2, 1, 3).reshape(-1, *states.shape[1:2], states.shape[3]))
    dims = {block.shape[-1] for block in blocks}
    if len(dims) != 1:
        raise ValueError(f"the components' states have different sizes {sorted(dims)}: no common space for a joint predictor")
    units = np.concatenate(blocks)
    start = units[:, :1]
    return units - start, start


def _predictor_params(method: str, params: Mapping[str, int], settings: TimeseriesSettings, seed: int = 0) -> dict:
    if method == "nn_delay":
        return {**params, "epochs": settings.nn_epochs, "lr": settings.nn_lr, "weight_decay": settings.nn_weight_decay,
                "seed": seed}
    return dict(params)


def _ranks(settings: TimeseriesSettings, width: int) -> list[int]:
    """The searched DMD ranks, clipped to the observables' dimension (a rank above it is the full
    rank: clipping keeps the table from printing a rank the fit never had)."""
    return sorted({min(int(r), width) for r in settings.rank})


def _grid(method: str, settings: TimeseriesSettings, s: int, fixed_delay: Mapping[str, int] | None,
          dim: int) -> list[dict]:
    if method == "knn":
        return [{"k": settings.k}]
    if method == "dmd":
        return [{"rank": r} for r in _ranks(settings, dim)]
    delays = [(tau, d) for tau, d in itertools.product(settings.tau, settings.d) if delay_depth(tau, d) <= s]
    if method == "dmd_delay":
        return [{"rank": r, "tau": tau, "d": d} for tau, d in delays for r in _ranks(settings, d * dim)]
    if method == "nn_delay":  # the thesis pairs its NN with the delay of its DMD & delay (Table 9.5)
        delays = [(fixed_delay["tau"], fixed_delay["d"])] if fixed_delay else delays
        return [{"hidden": h, "tau": tau, "d": d} for (tau, d), h in itertools.product(delays, settings.hidden)]
    raise ValueError(f"unknown prediction method {method!r}")


def _validation_split(simulations: Sequence[int], fraction: float) -> tuple[list[int], list[int]]:
    """Every ``1/fraction``-th training simulation is held out (deterministic, spread over the ids)."""
    sims = sorted(int(s) for s in simulations)
    n_val = max(1, int(round(fraction * len(sims))))
    if n_val >= len(sims):
        raise ValueError(f"{len(sims)} training simulations cannot spare {n_val} for validation")
    held = set(sims[int(i)] for i in np.linspace(0, len(sims) - 1, n_val).round())
    return [s for s in sims if s not in held], sorted(held)


def _forecast(method: str, params: Mapping, train: np.ndarray, test: np.ndarray, s: int,
              settings: TimeseriesSettings, seed: int = 0) -> np.ndarray:
    predictor = build_predictor(method, **_predictor_params(method, params, settings, seed)).fit(train)
    return predictor.predict(test[:, :s], test.shape[1] - s)


def choose_parameters(series: SeriesSet, train_simulations: Sequence[int], method: str, s: int,
                      settings: TimeseriesSettings, components: Sequence[str] | None = None,
                      fixed_delay: Mapping[str, int] | None = None) -> tuple[dict, pd.DataFrame]:
    """Step 3: the grid point with the lowest mean squared state error on held-out training
    simulations (never the test ones); returns it and every grid point's score."""
    fit_sims, val_sims = _validation_split(train_simulations, settings.validation_fraction)
    fit, _ = unit_series(series, fit_sims, components)
    val, _ = unit_series(series, val_sims, components)
    scores = []
    for params in _grid(method, settings, s, fixed_delay, fit.shape[-1]):
        try:
            predicted = _forecast(method, params, fit, val, s, settings)
            score = float(np.mean(np.sum((predicted - val[:, s:]) ** 2, axis=-1)))
        except np.linalg.LinAlgError:
            score = np.inf
        scores.append({**params, "score": score if np.isfinite(score) else np.inf})
    table = pd.DataFrame(scores)
    best = table.loc[table["score"].idxmin()].drop("score").to_dict()
    return {key: int(value) for key, value in best.items()}, table


def predict_states(series: SeriesSet, train_simulations: Sequence[int], test_simulations: Sequence[int],
                   method: str, params: Mapping, s: int, settings: TimeseriesSettings,
                   components: Sequence[str] | None = None, seed: int = 0) -> dict[str, np.ndarray]:
    """Step 4: predicted states ``{component: (S_test, e - s, U_c, D)}`` of the test simulations
    from their first ``s`` steps, one predictor fitted on all units of ``components``."""
    names = list(components or series.components)
    train, _ = unit_series(series, train_simulations, names)
    test, start = unit_series(series, test_simulations, names)
    predicted = _forecast(method, params, train, test, s, settings, seed) + start
    out, offset = {}, 0
    n_sims = len(test_simulations)
    for name in names:
        units = series.states[name].shape[2]
        block = predicted[offset : offset + n_sims * units]
        out[name] = block.reshape(n_sims, units, *block.shape[1:]).transpose(0, 2, 1, 3)
        offset += n_sims * units
    return out


@torch.no_grad()
def _decode(model: MeshAutoencoder, member: CollectionMember, states: np.ndarray, device: torch.device,
            batch_size: int = 64) -> np.ndarray:
    flat = states.reshape(-1, *states.shape[-2:])
    out = [model.decode_features(torch.as_tensor(flat[i : i + batch_size], dtype=torch.float32, device=device),
                                 member.name).double().cpu().numpy() for i in range(0, flat.shape[0], batch_size)]
    meshes = member.to_irregular(np.concatenate(out), model.input_kind)
    return meshes.reshape(*states.shape[:2], *meshes.shape[1:])


def score_predictions(models: TrainedModels, members: Sequence[CollectionMember], series: SeriesSet,
                      predicted: Mapping[str, np.ndarray], test_simulations: Sequence[int], s: int,
                      device: str = "auto", cache: dict | None = None) -> pd.DataFrame:
    """Step 5: RecErr (eq. (8.1)) of every decoded prediction against the true irregular mesh
    (``err_true``, eq. (9.10)) and against the model's reconstruction of it (``err_rec``, eq. (9.11)),
    one row per (component, simulation, predicted step). ``cache`` (a dict) keeps the decoded true
    states between calls with the same ``s``."""
    target = resolve_device(device)
    cache = {} if cache is None else cache
    rows = series.rows(test_simulations)
    frames = []
    for member in members:
        if member.name not in predicted:
            continue
        model = models.model_for(member.name)
        index = series.frames[member.name][rows][:, s:]
        truth = member.sequence.vertices[index.reshape(-1)].astype(np.float64).reshape(*index.shape, -1, 3)
        key = (member.name, s, tuple(int(t) for t in test_simulations))
        if key not in cache:
            cache[key] = _decode(model, member, series.states[member.name][rows][:, s:], target)
        reconstructed = cache[key]
        forecast = _decode(model, member, predicted[member.name], target)
        steps = np.broadcast_to(np.arange(s, series.states[member.name].shape[1]), index.shape)
        frames.append(pd.DataFrame({
            "component": member.name, "simulation": np.repeat(np.asarray(test_simulations), index.shape[1]),
            "step": steps.reshape(-1), "frame": index.reshape(-1),
            "err_true": reconstruction_error(truth.reshape(-1, *truth.shape[2:]), forecast.reshape(-1, *truth.shape[2:])),
            "err_rec": reconstruction_error(reconstructed.reshape(-1, *truth.shape[2:]), forecast.reshape(-1, *truth.shape[2:])),
        }))
    return pd.concat(frames, ignore_index=True)


def _model_rows(models, members, series, test_simulations, s, device, cache) -> pd.DataFrame:
    """The model's own reconstruction error on the predicted steps (Table 9.5's first row)."""
    rows = series.rows(test_simulations)
    own = {name: states[rows][:, s:] for name, states in series.states.items()}
    return score_predictions(models, members, series, own, test_simulations, s, device, cache)


def run_study(models: TrainedModels, members: Sequence[CollectionMember], settings: TimeseriesSettings,
              device: str = "auto", series: SeriesSet | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Every method (joint, and separate where configured or where the model has no common
    space) for every ``s``: ``(per-step errors, chosen parameters with their search scores)``.

    Per-step columns: ``s, scope (joint|separate), method, seed, component, simulation, step,
    frame, err_true, err_rec``; ``method = "model"`` is the model's own reconstruction."""
    members = list(members)
    series = series if series is not None else encode_series(models, members, settings.n_steps, device=device)
    train_sims, test_sims = split_simulations(members[0])
    joint = models.joint is not None
    results, chosen, cache = [], [], {}
    for s in settings.inputs:
        if not 1 <= s < settings.n_steps:
            raise ValueError(f"timeseries.inputs: s = {s} must lie in [1, n_steps = {settings.n_steps})")
        results.append(_model_rows(models, members, series, test_sims, s, device, cache).assign(s=s, scope="-", method="model", seed=0))
        scopes = ([("joint", None)] if joint else []) + [("separate", [name]) for name in series.components]
        delay_of: dict[tuple, dict] = {}
        for method in settings.methods:
            for scope, components in scopes:
                if scope != "joint" and joint and method not in settings.separate:
                    continue
                fixed = delay_of.get((scope, tuple(components or ())))
                started = time.perf_counter()
                params, scores = choose_parameters(series, train_sims, method, s, settings, components, fixed)
                if method == "dmd_delay":
                    delay_of[(scope, tuple(components or ()))] = {"tau": params["tau"], "d": params["d"]}
                seeds = list(settings.nn_seeds) if method == "nn_delay" else [0]
                for seed in seeds:
                    predicted = predict_states(series, train_sims, test_sims, method, params, s, settings, components, seed)
                    results.append(score_predictions(models, members, series, predicted, test_sims, s, device, cache)
                                   .assign(s=s, scope=scope, method=method, seed=seed))
                chosen.append({"s": s, "scope": scope, "method": method, "components": "+".join(components or ["all"]),
                               "params": params, "best_score": float(scores["score"].min()), "n_grid": len(scores)})
                log.info("s=%d %s %s (%s): %s from %d settings, %.1f s", s, scope, method, "+".join(components or ["all"]),
                         params, len(scores), time.perf_counter() - started)
    per_step = pd.concat(results, ignore_index=True)
    columns = ["s", "scope", "method", "seed", "component", "simulation", "step", "frame", "err_true", "err_rec"]
    return per_step[columns], pd.DataFrame(chosen)


def summarize_predictions(per_step: pd.DataFrame) -> pd.DataFrame:
    """Mean RecErr per (s, scope, method): averaged over components, test simulations and
    predicted steps per seed, then mean and std over seeds (the NN's three training runs)."""
    per_seed = per_step.groupby(["s", "scope", "method", "seed"], sort=False)[["err_true", "err_rec"]].mean()
    grouped = per_seed.groupby(level=["s", "scope", "method"], sort=False)
    spread = grouped.std(ddof=0).add_suffix("_std")
    summary = pd.concat([grouped.mean(), spread, grouped.size().rename("n_seeds")], axis=1)
    return summary.reset_index()
