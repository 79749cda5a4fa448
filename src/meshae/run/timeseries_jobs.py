"""Run layer of the time-series study (§9.2, Table 9.5): paths, configs and files around
:mod:`meshae.studies.timeseries`, for ``workflow/rules/timeseries.smk`` and the console.

Stages (each a function of a composed config, as :mod:`meshae.run.steps`):

* :func:`features_step` — the states of every simulation under one trained run,
  ``<results>/timeseries/features/<dataset>/<model>/<run key>.npz`` (cached per training run:
  a new predictor setting reuses them).
* :func:`predict_step` — parameter search, predictions and their errors for one run,
  ``<results>/timeseries/<table>/<dataset>/<model>/seed<k>/{per_step.csv, chosen.json}``, logged
  to MLflow (experiment = the table).
* :func:`table_step` — ``<results>/tables/<table>.{md,csv}`` with the thesis's TRUCK values
  beside ours, and Fig. 9.5 per model, ``<results>/figures/<table>_fig_9_5_<dataset>_<model>.png``.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any, Sequence

from omegaconf import DictConfig, OmegaConf

from meshae.run.config import check_config, config_hash, run_dir_of, run_key
from meshae.utils.atomic import atomic_path, atomic_write_text

__all__ = ["features_path", "prediction_dir", "figure_path", "settings_of", "features_step", "predict_step",
           "table_step", "load_series", "run_timeseries_job"]

log = logging.getLogger("meshae.timeseries")


def features_path(cfg: DictConfig) -> Path:
    return Path(cfg.paths.results) / "timeseries" / "features" / cfg.dataset.name / cfg.model.name / f"{run_key(cfg)}.npz"


def prediction_dir(cfg: DictConfig) -> Path:
    return Path(cfg.paths.results) / "timeseries" / cfg.table.name / cfg.dataset.name / cfg.model.name / f"seed{cfg.train.seed}"


def figure_path(cfg: DictConfig, dataset: str, model: str) -> Path:
    return Path(cfg.paths.results) / "figures" / f"{cfg.table.name}_fig_9_5_{dataset}_{model}.png"


def settings_of(cfg: DictConfig):
    """:class:`TimeseriesSettings` from the ``timeseries`` section."""
    from meshae.studies.timeseries import TimeseriesSettings

    ts = OmegaConf.to_container(cfg.timeseries, resolve=True)
    search, nn = ts["search"], ts["nn"]
    return TimeseriesSettings(
        n_steps=ts["n_steps"], inputs=tuple(ts["inputs"]), k=ts["k"], methods=tuple(ts["methods"]),
        separate=tuple(ts["separate"]), rank=tuple(search["rank"]), tau=tuple(search["tau"]), d=tuple(search["d"]),
        hidden=tuple(search["hidden"]), validation_fraction=search["validation_fraction"], nn_epochs=nn["epochs"],
        nn_lr=nn["lr"], nn_weight_decay=nn["weight_decay"], nn_seeds=tuple(nn["seeds"]),
    )


def _models_and_members(cfg: DictConfig):
    from meshae.run.steps import load_members
    from meshae.training.bundle import load_model_bundle
    from meshae.training.loop import resolve_device

    run_dir = Path(run_dir_of(cfg))
    models = load_model_bundle(run_dir / "model.pt", device=resolve_device(cfg.train.device))
    kind = next(iter(models.units().values())).input_kind
    return models, load_members(cfg, kind)


def features_step(cfg: DictConfig) -> Path:
    """Encode every simulation's first ``timeseries.n_steps`` steps under the run of ``cfg``."""
    import numpy as np

    from meshae.studies.timeseries import encode_series

    check_config(cfg)
    models, members = _models_and_members(cfg)
    series = encode_series(models, members, int(cfg.timeseries.n_steps), device=cfg.train.device)
    path = features_path(cfg)
    arrays = {"simulations": series.simulations}
    for name in series.components:
        arrays[f"states/{name}"], arrays[f"frames/{name}"] = series.states[name], series.frames[name]
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as handle:
            np.savez_compressed(handle, **arrays)
    log.info("features of %s/%s (%s): %s", cfg.dataset.name, cfg.model.name, run_key(cfg),
             {name: series.states[name].shape for name in series.components})
    return path


def load_series(path: str | Path, n_steps: int):
    """The :class:`SeriesSet` of a features file; fails naming the file when it does not fit."""
    import numpy as np

    from meshae.studies.timeseries import SeriesSet

    with np.load(path) as data:
        names = [key.split("/", 1)[1] for key in data.files if key.startswith("states/")]
        states = {name: data[f"states/{name}"] for name in names}
        frames = {name: data[f"frames/{name}"] for name in names}
        simulations = data["simulations"]
    steps = {values.shape[1] for values in states.values()}
    if steps != {n_steps}:
        raise ValueError(f"{path}: features of {sorted(steps)} steps, the config asks for {n_steps}; rebuild them")
    return SeriesSet(states, simulations, frames)


def predict_step(cfg: DictConfig) -> Path:
    """Search, predict, decode and score every method of ``cfg.timeseries`` for one run."""
    import torch

    from meshae.studies.timeseries import run_study, summarize_predictions

    check_config(cfg)
    if cfg.train.threads > 0:
        torch.set_num_threads(cfg.train.threads)
    settings = settings_of(cfg)
    path = features_path(cfg)
    if not path.exists():
        features_step(cfg)
    series = load_series(path, settings.n_steps)
    models, members = _models_and_members(cfg)
    per_step, chosen = run_study(models, members, settings, device=cfg.train.device, series=series)
    out = prediction_dir(cfg)
    atomic_write_text(out / "per_step.csv", per_step.to_csv(index=False))
    summary = summarize_predictions(per_step)
    payload = {"table": cfg.table.name, "dataset": cfg.dataset.name, "model": cfg.model.name, "seed": int(cfg.train.seed),
               "run": run_key(cfg), "timeseries_hash": timeseries_hash(cfg), "chosen": chosen.to_dict("records"),
               "summary": summary.to_dict("records")}
    atomic_write_text(out / "chosen.json", json.dumps(payload, indent=1, default=_plain) + "\n")
    _log_to_mlflow(cfg, summary, out)
    return out / "chosen.json"


def _plain(value: Any) -> Any:
    import numpy as np

    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def _log_to_mlflow(cfg: DictConfig, summary, out: Path) -> None:
    from meshae.run.steps import make_tracker

    tracker = make_tracker(cfg)
    if not tracker.enabled:
        return
    tracker.start(f"{cfg.model.name}-{cfg.dataset.name}-seed{cfg.train.seed}",
                  tags={"table": cfg.table.name, "run": run_key(cfg), "stage": "timeseries"})
    metrics = {}
    for row in summary.to_dict("records"):
        name = f"{row['method']}_{row['scope']}_s{row['s']}".replace("-", "model")
        metrics[f"pred_err_true/{name}"], metrics[f"pred_err_rec/{name}"] = row["err_true"], row["err_rec"]
    tracker.log_metrics(metrics)
    tracker.log_artifact(out / "per_step.csv", "timeseries")
    tracker.log_artifact(out / "chosen.json", "timeseries")
    tracker.end()


def timeseries_hash(cfg: DictConfig) -> str:
    """Digest of the run and the ``timeseries`` section: a changed predictor setting re-runs the predictions."""
    import hashlib

    text = json.dumps({"train": config_hash(cfg), "timeseries": OmegaConf.to_container(cfg.timeseries, resolve=True)},
                      sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def table_step(cfg: DictConfig, chosen_files: Sequence[str | Path]) -> Path:
    """Table 9.5 from the predictions of every run, the thesis's TRUCK values beside ours, and Fig. 9.5."""
    import pandas as pd

    from meshae.studies.timeseries_table import assemble_timeseries_table, figure_error_over_time, write_timeseries_table

    check_config(cfg)
    runs = []
    for path in chosen_files:
        payload = json.loads(Path(path).read_text())
        per_step = pd.read_csv(Path(path).parent / "per_step.csv")
        runs.append((payload, per_step))
    table = assemble_timeseries_table(runs, thesis_setting_prefix="s")
    out = Path(cfg.paths.tables) / f"{cfg.table.name}.md"
    write_timeseries_table(table, out, title=cfg.table.title, notes=list(cfg.table.notes))
    for payload, per_step in runs:
        if int(payload["seed"]) != int(cfg.table.seeds[0]):
            continue
        figure = figure_error_over_time(per_step, title=f"{payload['model']} on {payload['dataset']}: DMD & delay embedding")
        target = figure_path(cfg, payload["dataset"], payload["model"])
        with atomic_path(target) as tmp:
            figure.savefig(tmp, dpi=120, format="png")
    return out


def run_timeseries_job(smk: Any, stage: str) -> None:
    """Body of ``workflow/scripts/timeseries_<stage>.py`` for the Snakemake job object ``smk``."""
    from meshae.run.config import compose_config
    from meshae.run.snakemake_job import job_scope

    with job_scope(smk):
        names = dict(smk.wildcards.items())
        overrides = [f"paths.results={smk.config['results'].rstrip('/')}", f"experiment={names.get('table') or smk.params.table}"]
        if "dataset" in names:
            overrides.append(f"dataset={names['dataset']}")
        if "model" in names:
            overrides.append(f"model={names['model']}")
        seed = names.get("seed", getattr(smk.params, "seed", None) if hasattr(smk, "params") else None)
        if seed is not None and "dataset" in names:
            overrides.append(f"train.seed={seed}")
        cfg = compose_config(overrides + [f"train.threads={smk.threads}", *smk.config.get("overrides", [])])
        if stage == "features":
            if run_key(cfg) != names["run"]:
                raise SystemExit(f"timeseries features: the job composed run {run_key(cfg)}, its output names {names['run']}")
            features_step(cfg)
        elif stage == "predict":
            predict_step(cfg)
        elif stage == "table":
            table_step(cfg, list(smk.input))
        else:
            raise ValueError(f"unknown time-series stage {stage!r}")
