"""The pipeline steps as plain functions of a composed config (``DictConfig``):
:func:`prepare_step` → :func:`train_step` → :func:`evaluate_step` → :func:`table_step`.

Each reads and writes only the paths of ``cfg.paths`` (layout below), so Snakemake rules and
the console scripts (:mod:`meshae.cli`) are thin wrappers around them::

    <results>/prepare/<dataset>/index.json, <seq>.npz, <seq>.json      (prepare)
    <results>/prepare_sr/<dataset>/index.json, <seq>.npz/.json/.sr.npz (prepare_sr: SR collection)
    <results>/train/<dataset>/<model>/seed<k>-<hash>/model.pt          (train: model bundle; one run
                                                  .../config.yaml      shared by every table with the
                                                  .../run.json         same train config hash)
                                                  .../figures/loss_curve.png
                                                  .../resume/          (checkpoints while running)
    <results>/evaluate/<table>/<dataset>/<model>/seed<k>/per_shape.csv (RecErr per test shape)
                                                     .../summary.json  (mean/std/median per column)
                                                     .../figures/error_map_<seq>.png (median and
                                                          worst test shape of each connectivity)
    <results>/tables/<table>.csv, <table>.md                           (table)
    <results>/mlflow.db, <results>/mlartifacts/                        (MLflow store)
"""

from __future__ import annotations

import json
import logging
import math
import shutil
import time
from pathlib import Path
from typing import Any, Mapping, Sequence

from omegaconf import DictConfig, OmegaConf

from meshae.run.config import ConfigError, check_config, config_hash, eval_dir_of, flatten, run_dir_of, to_plain
from meshae.run.tracking import NOTE_TAG, Tracker, default_tracking_uri, local_artifact_root, view_column
from meshae.utils.atomic import atomic_write_text

__all__ = ["train_settings", "prepare_step", "prepare_sr_step", "load_members", "train_step", "evaluate_step", "table_step", "make_tracker", "summary_paths", "code_version", "model_kwargs",
           "experiment_description", "scaled_suffix"]

log = logging.getLogger(__name__)
_MODEL_KEYS = ("name", "arch", "latent_dim", "eval_batch_size", "seed_independent", "closed_form", "train",
               "max_vertices")


def code_version() -> str:
    """``meshae <version>`` plus the git commit of the checkout, when there is one."""
    import subprocess

    import meshae
    from meshae.paths import project_root

    version = f"meshae {meshae.__version__}"
    try:
        commit = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=project_root(), capture_output=True,
                                text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        commit = ""
    return f"{version} ({commit})" if commit else version


def model_kwargs(cfg: DictConfig) -> dict[str, Any]:
    """Constructor kwargs of ``cfg.model`` beyond ``n_vertices`` / ``latent_dim`` (the model's own
    keys, or the ``params`` of a ``generic_schema`` model)."""
    section = to_plain(cfg, ["model"])["model"]
    kwargs = {key: value for key, value in section.items() if key not in (*_MODEL_KEYS, "params")}
    kwargs.update(section.get("params") or {})
    return kwargs


# train settings of the run layer, not of the training loop
_RUN_LAYER_TRAIN_KEYS = ("test_every",)


def effective_train(resolved: Mapping[str, Any]) -> dict[str, Any]:
    """``train`` with the model's own ``model.train`` on top (all keys, run-layer ones included)."""
    unknown = sorted(set(resolved["model"].get("train") or {}) - set(resolved["train"]))
    if unknown:
        raise ConfigError(f"model.train sets {unknown}, which are not train settings ({sorted(resolved['train'])})")
    return {**resolved["train"], **(resolved["model"].get("train") or {})}


def train_settings(resolved: Mapping[str, Any]):
    """``TrainSettings`` of a resolved config: ``train`` with the model's own ``model.train`` on top."""
    from meshae.training import TrainSettings

    merged = effective_train(resolved)
    return TrainSettings(**{key: value for key, value in merged.items() if key not in _RUN_LAYER_TRAIN_KEYS})


def make_tracker(cfg: DictConfig) -> Tracker:
    """The MLflow tracker of ``cfg.tracking`` (default: SQLite under ``paths.results``, artifacts
    in ``<results>/mlartifacts`` at relocatable locations), its experiment described by
    :func:`experiment_description`."""
    uri = cfg.tracking.uri or default_tracking_uri(cfg.paths.results)
    return Tracker(uri, cfg.tracking.experiment, artifact_root=local_artifact_root(uri), enabled=cfg.tracking.enabled,
                   description=experiment_description(cfg))


def scaled_suffix(scale: float) -> str:
    """The metric-name suffix of a table's print scale: ``"_x100"`` for the SYN tables' x100, ``""`` for 1."""
    return "" if float(scale) == 1.0 else f"_x{float(scale):g}"


def _model_label(name: str) -> str:
    from meshae.studies.tables import MODEL_LABELS

    return MODEL_LABELS.get(name, name)


def experiment_description(cfg: DictConfig) -> str:
    """The MLflow experiment's description (Markdown): the table, what it reproduces, its runs,
    the metric names to look at, its notes. :func:`table_step` appends the latest table."""
    table = cfg.table
    title = table.title or table.name
    what = (f"reproduces Table {table.thesis_table} of S. Hahner's thesis (2024)" if table.thesis_table
            else "no thesis table of its own")
    suffix = scaled_suffix(table.scale)
    if suffix:
        metric = (f"`rec_err_mean{suffix}/<column>` = RecErr (eq. 8.1) x{float(table.scale):g}, as the table prints it "
                  f"(unscaled: `rec_err_mean/<column>`)")
    else:
        metric = "`rec_err_mean/<column>` = RecErr (eq. 8.1), as the table prints it"
    models = ", ".join(_model_label(name) for name in table.models) or "-"
    lines = [
        f"**{title}** — {what}.",
        "",
        f"Runs: one per model x dataset x seed — {models} on {', '.join(table.datasets) or '-'}; "
        f"seeds {', '.join(str(seed) for seed in table.seeds) or '-'}. Run name `<model>-<dataset>-seed<k>`; "
        "tags `model`, `dataset`, `seed`.",
        f"Metrics: {metric}; `rec_err_median`, `rec_err_std` alike; training loss per epoch `train_loss[/<sequence>]`.",
        "Artifacts of a run: `figures/` (loss curve, error maps), `evaluation/` (per-shape CSV, summary), "
        "`config.yaml`, `model.pt`.",
        f"Table: `tables/{table.name}.md` in the results folder (copied below once built).",
    ]
    notes = [str(note) for note in table.notes]
    if notes:
        lines += ["", *[f"- {note}" for note in notes]]
    return "\n".join(lines)


def _run_description(cfg: DictConfig, fingerprint: str) -> str:
    table = cfg.table
    thesis = f"Table {table.thesis_table}: " if table.thesis_table else ""
    return "\n".join([
        f"**{_model_label(cfg.model.name)} on {cfg.dataset.name}, seed {cfg.train.seed}** — trained for "
        f"`{table.name}` ({thesis}{table.title or table.name}).",
        "",
        f"Train config hash `{fingerprint}`: every table with the same training settings evaluates this run.",
        "Figures: `figures/loss_curve.png`; after evaluation `figures/error_map_<sequence>.png` (median and worst test shape).",
        "",
        "Evaluations:",
    ])


def _with_evaluation_line(note: str, key: str, line: str) -> str:
    """``note`` with its line starting with ``key`` replaced by ``line`` (appended if absent)."""
    return "\n".join([*(kept for kept in note.splitlines() if not kept.startswith(key)), line])


def _load_normalized(cfg: DictConfig):
    from meshae.datasets.contract import load_collection
    from meshae.studies.reconstruction import normalize_sequences

    sequences = load_collection(cfg.paths.prepared)
    return normalize_sequences(sequences, mode=cfg.dataset.normalization.mode, method=cfg.dataset.normalization.method)


def load_members(cfg: DictConfig, kind: str | None = None):
    """The collection of ``cfg.dataset`` as :class:`CollectionMember`s: normalized irregular
    frames, with the SR collection (``paths.prepared_sr``) when the model takes SR meshes."""
    from meshae.remesh.collection import load_sr_collection
    from meshae.run.config import model_input_kind
    from meshae.studies.reconstruction import collection_members

    kind = kind or model_input_kind(cfg)
    semiregular = load_sr_collection(cfg.paths.prepared_sr) if kind == "semiregular" else None
    members = collection_members(_load_normalized(cfg), semiregular, test_only=list(cfg.dataset.test_only))
    return _within_size_limit(cfg, members)


def _within_size_limit(cfg: DictConfig, members):
    """The members a per-connectivity model with ``model.max_vertices`` can take (the others logged)."""
    limit = cfg.model.get("max_vertices")
    if limit is None:
        return members
    kept = [m for m in members if m.sequence.n_vertices <= limit]
    for member in members:
        if member not in kept:
            log.warning("%s: not trained or evaluated on %r (%d vertices > model.max_vertices = %d)", cfg.model.name,
                        member.name, member.sequence.n_vertices, limit)
    if not kept:
        raise ValueError(f"model.max_vertices = {limit}: no connectivity of {cfg.dataset.name} is small enough for "
                         f"{cfg.model.name} (sizes {[m.sequence.n_vertices for m in members]})")
    return kept


def _write_json(path: Path, payload: dict[str, Any]) -> Path:
    return atomic_write_text(path, json.dumps(payload, indent=1, sort_keys=True) + "\n")


def prepare_step(cfg: DictConfig) -> Path:
    """Load or generate ``cfg.dataset`` and write it as a collection to ``paths.prepared``."""
    from meshae.datasets.registry import prepare_dataset

    check_config(cfg)
    params = OmegaConf.to_container(cfg.dataset.params, resolve=True)
    out_dir = prepare_dataset(cfg.dataset.loader, cfg.paths.prepared, **params)
    log.info("prepared %s in %s", cfg.dataset.name, out_dir)
    return Path(out_dir) / "index.json"


def prepare_sr_step(cfg: DictConfig, remeshings: Mapping[str, str | Path] | None = None) -> Path:
    """The SR collection of ``cfg.dataset`` in ``paths.prepared_sr`` (§6.2.4, §7.2).

    ``dataset.semiregular: native`` (SYN) wraps the sequences with their own patch table;
    ``remesh`` transfers each sequence's template remeshing to its frames: ``remeshings``
    (``{sequence: npz}``, the Snakemake job's inputs) or ``<paths.remeshed>/<loader>/<seq>.npz``,
    remeshed here (cached by content) when missing — the same files Table 7.1's jobs write.
    """
    from meshae.datasets.contract import load_collection
    from meshae.remesh.collection import prepare_sr_collection

    check_config(cfg)
    mode = cfg.dataset.semiregular
    sequences = load_collection(cfg.paths.prepared)
    info = {"dataset": cfg.dataset.name, "semiregular": mode, "code_version": code_version()}
    if mode == "native":
        native = _native_patch_tables(cfg, sequences)
        out = prepare_sr_collection(sequences, cfg.paths.prepared_sr, native=native, info=info)
    elif mode == "remesh":
        paths = dict(remeshings or {})
        for sequence in sequences:
            paths.setdefault(sequence.name, _remeshing_path(cfg, sequence.name))
        out = prepare_sr_collection(sequences, cfg.paths.prepared_sr, remeshings=paths, info=info)
    else:
        raise ConfigError(f"dataset {cfg.dataset.name!r} has no SR collection (dataset.semiregular is null)")
    log.info("prepared the SR collection of %s in %s", cfg.dataset.name, out.parent)
    return out


def _native_patch_tables(cfg: DictConfig, sequences) -> dict:
    """``{sequence: (patch table, level)}`` of natively SR sequences: SYN's one grid, or the
    authors' GALLOP SR meshes (``gallop_sr``), whose patches are recovered from their base mesh."""
    if cfg.dataset.loader == "syn":
        from meshae.datasets.syn import SYN_SUBDIVISIONS, triangle_grid
        from meshae.remesh.collection import patch_table_of_grid

        level = int(round(math.log2(SYN_SUBDIVISIONS)))
        table = patch_table_of_grid(triangle_grid(SYN_SUBDIVISIONS)[0], level)
        return {sequence.name: (table, level) for sequence in sequences}
    if cfg.dataset.loader == "gallop_sr":
        from meshae.datasets.readers import read_mesh
        from meshae.remesh.collection import patch_table_of_semiregular

        tables = {}
        for sequence in sequences:
            level, base = int(sequence.info["refinement_level"]), sequence.info.get("base_mesh")
            if not base:
                raise ConfigError(f"{sequence.name}: its base mesh file is missing, so its patches cannot be recovered")
            tables[sequence.name] = (patch_table_of_semiregular(sequence.faces, read_mesh(base).faces, level), level)
        return tables
    raise ConfigError(f"dataset.semiregular=native is known for the syn and gallop_sr loaders, not {cfg.dataset.loader!r}")


def _remeshing_path(cfg: DictConfig, name: str) -> Path:
    """``<paths.remeshed>/<loader>/<name>.npz``, made by Table 7.1's remesh job body if absent."""
    path = Path(cfg.paths.remeshed) / cfg.dataset.loader / f"{name}.npz"
    if not path.exists():
        from meshae.run.remesh_jobs import remesh_now

        remesh_now(cfg.dataset.loader, name, path)
    return path


def train_step(cfg: DictConfig) -> Path:
    """Fit ``cfg.model`` on the training split of the prepared dataset; log the run to MLflow.

    Writes ``model.pt``, ``config.yaml``, ``run.json`` and the loss curve
    ``figures/loss_curve.png`` (also an MLflow artifact) into the run directory
    (:func:`meshae.run.config.run_dir_of`). An interrupted
    run with the same config resumes from ``run_dir/resume`` (and continues its MLflow run).
    """
    check_config(cfg)  # before the slow imports: a bad config fails at once
    from meshae.models import build_model
    from meshae.studies.reconstruction import fit_models, rec_err_curve
    from meshae.training import TrainingDivergedError
    from meshae.training.bundle import JOINT, save_model_bundle

    run_dir = Path(run_dir_of(cfg))
    resume_dir = run_dir / "resume"
    fingerprint = config_hash(cfg)
    resolved = to_plain(cfg)
    settings = train_settings(resolved)
    model_params = model_kwargs(cfg)
    members = load_members(cfg)

    tracker = make_tracker(cfg)
    run_id_file = resume_dir / f"mlflow-run-{fingerprint}.txt"
    resumed_id = run_id_file.read_text().strip() if run_id_file.exists() else None
    version = code_version()
    tags = {"table": cfg.table.name, "dataset": cfg.dataset.name, "model": cfg.model.name,
            "seed": str(cfg.train.seed), "config_hash": fingerprint, "code_version": version}
    run_id = tracker.start(f"{cfg.model.name}-{cfg.dataset.name}-seed{cfg.train.seed}",
                           tags={**tags, NOTE_TAG: _run_description(cfg, fingerprint)}, run_id=resumed_id)
    if run_id is not None:
        atomic_write_text(run_id_file, run_id)
    tracker.log_params(flatten(resolved))

    def build(sequence):
        return build_model(cfg.model.arch, sequence.n_vertices, cfg.model.latent_dim, **model_params)

    started = time.perf_counter()
    try:
        models, histories = fit_models(
            members, build, settings, checkpoint_dir=resume_dir, fingerprint=fingerprint,
            # a joint model logs train_loss and train_loss/<connectivity>; per-connectivity ones train_loss/<seq>
            callbacks_for=lambda name: [tracker.epoch_logger(prefix="" if name == JOINT else name)],
            test_every=int(effective_train(resolved)["test_every"]), test_batch_size=int(cfg.model.eval_batch_size),
        )
    except KeyboardInterrupt:
        tracker.end("KILLED")
        raise
    except TrainingDivergedError:
        tracker.end("FAILED")
        raise
    seconds = time.perf_counter() - started

    bundle = save_model_bundle(run_dir / "model.pt", models, info={"config_hash": fingerprint, "code_version": version})
    config_path = atomic_write_text(run_dir / "config.yaml", OmegaConf.to_yaml(OmegaConf.create(resolved)))
    final = {f"final_train_loss/{name}": history[-1]["train_loss"] for name, history in histories.items()}
    final["train_seconds"] = seconds
    final["parameters"] = models.n_parameters  # a joint model counted once
    tracker.log_metrics(final, step=settings.epochs)
    tested = {name: rec_err_curve(history) for name, history in histories.items()}  # train.test_every
    tested = {name: points for name, points in tested.items() if points}
    loss_curve = _write_figure(run_dir / "figures" / "loss_curve.png", lambda: _loss_curve(cfg, histories, tested))
    if loss_curve is not None:
        tracker.log_artifact(loss_curve, "figures")
    if cfg.tracking.log_checkpoint:
        tracker.log_artifact(bundle)
    tracker.log_artifact(config_path)
    tracker.end()
    info = {"run_id": run_id, "tracking_uri": tracker.uri if tracker.enabled else None,
            "experiment": cfg.tracking.experiment, "table": cfg.table.name, "config_hash": fingerprint, "code_version": version,
            "train_seconds": seconds, "parameters": models.n_parameters,
            "trained_on": [m.name for m in members if not m.test_only],
            "test_only": [m.name for m in members if m.test_only],
            "remeshings": remeshing_keys(members),
            "final_train_loss": {name: history[-1]["train_loss"] for name, history in histories.items()},
            # per epoch, for Table 8.10's convergence column (meshae.studies.convergence)
            "train_loss_history": {name: [epoch["train_loss"] for epoch in history] for name, history in histories.items()},
            "epoch_seconds_history": {name: [epoch.get("epoch_seconds") for epoch in history]
                                      for name, history in histories.items()},
            # all epochs', a resumed run's earlier ones included (train_seconds: this call's wall time)
            "epoch_seconds_total": float(sum(epoch.get("epoch_seconds") or 0.0 for history in histories.values()
                                             for epoch in history))}
    if tested:  # the test curve, unscaled RecErr (eq. 8.1)
        info["test_rec_err_history"] = tested
    out = _write_json(run_dir / "run.json", info)
    shutil.rmtree(resume_dir, ignore_errors=True)
    log.info("trained %s on %s (seed %d) in %.1f s (its epochs, a resumed run's earlier ones included: %.1f s) -> %s",
             cfg.model.name, cfg.dataset.name, cfg.train.seed, seconds, info["epoch_seconds_total"], run_dir)
    return out


def remeshing_keys(members) -> dict[str, str]:
    """``{sequence: remeshing key}`` of the members an SR model sees (none for SYN, which is SR
    natively, or for models of the irregular meshes): the provenance ``run.json`` records."""
    keys = {}
    for member in members:
        remeshing = member.semiregular.sequence.info.get("remeshing") if member.semiregular is not None else None
        if remeshing and remeshing.get("key"):
            keys[member.name] = str(remeshing["key"])[:12]
    return keys


def check_same_remeshings(trained: Mapping[str, str], current: Mapping[str, str], run_dir: Path) -> None:
    """Refuse to evaluate an SR model on another remeshing than it was trained on: the run's key
    (its config hash) does not name the remeshing, which lives in ``paths.prepared_sr``."""
    changed = {name: (key, current[name]) for name, key in trained.items() if name in current and current[name] != key}
    if changed:
        listed = ", ".join(f"{name}: trained on {old}, now {new}" for name, (old, new) in sorted(changed.items()))
        raise ValueError(f"{run_dir}: the SR collection changed since training ({listed}); retrain this run "
                         "(delete its run directory or `snakemake --forcerun train`)")


def load_trained_run(experiment: str, model: str, seed: int = 0, results: str = "results"):
    """``(cfg, joint model)`` of one trained run of ``experiment``'s plan on the CPU, for the
    diagnostics that load one (``benchmarks/bench_*.py``); the model's ``joint`` unit."""
    from meshae.run.config import run_config
    from meshae.training.bundle import load_model_bundle

    cfg = run_config(experiment, model, seed, results)
    return cfg, load_model_bundle(Path(run_dir_of(cfg)) / "model.pt", device="cpu").joint


def evaluate_step(cfg: DictConfig) -> Path:
    """Reconstruct the test split, RecErr (eq. (8.1)) per shape and its summary (§8.2).

    Writes ``per_shape.csv``, ``embeddings.npz`` (the hidden representation of every test frame,
    per sequence), ``summary.json`` and ``figures/error_map_<sequence>.png`` (median and worst test
    shape of each connectivity, :func:`_error_maps`) into ``paths.eval_dir`` and logs the summary
    metrics and the files to the training run in MLflow. With ``evaluate.dataset`` set (train
    here, test there, Table 8.7) the run is evaluated on that dataset's test split instead, in
    ``<eval_dir>/on_<dataset>``, its columns named ``<column>_from_<training dataset>``.
    """
    check_config(cfg)  # before the slow imports: a bad config fails at once
    import numpy as np
    import torch

    from meshae.studies.reconstruction import per_shape_errors, summarize
    from meshae.training.bundle import load_model_bundle
    from meshae.training.loop import resolve_device

    if cfg.train.threads > 0:
        torch.set_num_threads(cfg.train.threads)
    run_dir, eval_dir = Path(run_dir_of(cfg)), Path(eval_dir_of(cfg))
    run_info = json.loads((run_dir / "run.json").read_text()) if (run_dir / "run.json").exists() else {}
    fingerprint = config_hash(cfg, "train")
    if run_info.get("config_hash") not in (None, fingerprint):
        raise ValueError(f"{run_dir}: trained with config {run_info['config_hash']}, evaluating with {fingerprint}; retrain first")
    _check_eval_dir_holds_no_other_config(eval_dir, fingerprint, config_hash(cfg, "evaluate"))
    device = resolve_device(cfg.train.device)
    models = load_model_bundle(run_dir / "model.pt", device=device)
    kind = next(iter(models.units().values())).input_kind
    test_cfg, suffix = _test_config(cfg)
    members = load_members(test_cfg, kind)
    if not suffix:  # the training dataset itself: its SR models must see the remeshing they learned on
        check_same_remeshings(run_info.get("remeshings") or {}, remeshing_keys(members), run_dir)
    dataset = test_cfg.dataset
    shape_key = list(dataset.shape_key) if dataset.shape_key else None
    embeddings: dict = {}
    per_shape = per_shape_errors(models, members, shape_key=shape_key, device=str(device),
                                 batch_size=cfg.model.eval_batch_size, embeddings=embeddings)
    if dataset.report_by == "sequence":
        columns = dict(dataset.report_columns)
        per_shape["column"] = [columns.get(name, name) + suffix for name in per_shape["sequence"]]
        groups = summarize(per_shape, by="column")
    else:
        per_shape["column"] = dataset.name + suffix
        groups = summarize(per_shape, dataset=dataset.name + suffix)
    csv_path = eval_dir / "per_shape.csv"
    atomic_write_text(csv_path, per_shape.to_csv(index=False))
    figures = _error_maps(cfg, dataset, models, members, per_shape, eval_dir / "figures", str(device))
    embeddings_path = _save_embeddings(eval_dir / "embeddings.npz", embeddings)
    if models.joint is not None and models.joint.global_embedding and not suffix:
        figure = _joint_embedding_figure(cfg, models.joint, members, eval_dir / "figures", str(device))
        figures += [figure] if figure is not None else []
    summary = {"table": cfg.table.name, "dataset": cfg.dataset.name, "test_dataset": dataset.name, "model": cfg.model.name,
               "seed": int(cfg.train.seed), "config_hash": fingerprint, "evaluate_hash": config_hash(cfg, "evaluate"),
               "groups": groups, "code_version": code_version(),
               "run_id": run_info.get("run_id"), "overall_mean": float(np.mean(per_shape["rec_err"]))}
    tracker = make_tracker(cfg)
    if tracker.enabled:
        summary["run_id"] = _log_evaluation_metrics(tracker, cfg, groups, summary, dataset.name, suffix, len(per_shape),
                                                     run_info.get("run_id"))
    out = _write_json(eval_dir / "summary.json", summary)
    if tracker.enabled:
        tracker.log_artifact(csv_path, "evaluation")
        tracker.log_artifact(embeddings_path, "evaluation")
        tracker.log_artifact(out, "evaluation")
        for figure in figures:  # evaluated on another dataset: beside the run's own figures
            tracker.log_artifact(figure, "figures" + (f"/on_{dataset.name}" if suffix else ""))
        tracker.end()
    log.info("evaluated %s on %s (seed %d): %s", cfg.model.name, cfg.dataset.name, cfg.train.seed,
             {k: round(v["mean"], 6) for k, v in groups.items()})
    return out


def _log_evaluation_metrics(tracker, cfg: DictConfig, groups: Mapping[str, Any], summary: Mapping[str, Any],
                            test_dataset: str, suffix: str, n_shapes: int, run_id: str | None) -> str:
    """Reopen the training run in MLflow and log an evaluation's RecErr per column (unscaled and at
    the table's print scale), its line in the run's description and the runs table's columns;
    returns the run id."""
    run_id = tracker.start(f"{cfg.model.name}-{cfg.dataset.name}-seed{cfg.train.seed}",
                           tags={"table": cfg.table.name, "config_hash": summary["config_hash"]}, run_id=run_id)
    # unscaled (the summaries' numbers) and at the table's print scale (SYN: x100), e.g. rec_err_mean_x100/syn
    scale, scaled = float(cfg.table.scale), scaled_suffix(cfg.table.scale)
    metrics = {}
    for column, stats in groups.items():
        if "model_mse" in stats:
            metrics[f"model_mse/{column}"] = stats["model_mse"]
        for stat in ("mean", "std", "median"):
            metrics[f"rec_err_{stat}/{column}"] = stats[stat]
            if scaled:
                metrics[f"rec_err_{stat}{scaled}/{column}"] = stats[stat] * scale
    metrics["rec_err_mean"] = summary["overall_mean"]
    if scaled:
        metrics[f"rec_err_mean{scaled}"] = summary["overall_mean"] * scale
    tracker.log_metrics(metrics)
    key = f"- `{cfg.table.name}`" + (f" on {test_dataset}" if suffix else "") + ":"
    cells = ", ".join(f"{column} {stats['mean'] * scale:.4g}" for column, stats in groups.items())
    line = f"{key} RecErr{f' x{scale:g}' if scaled else ''} {cells} (mean over {n_shapes} test shapes)"
    note = tracker.run_tags().get(NOTE_TAG, "")
    tracker.describe_run(_with_evaluation_line(note, key, line))
    shown = [view_column("metrics", f"rec_err_mean{scaled}/{column}") for column in groups]
    tracker.add_view_columns(shown, order_by=shown[0] if shown else None)  # the runs table's RecErr columns
    return run_id


def convergence_table_step(cfg: DictConfig, runs: Mapping[str, Sequence[str | Path]]) -> Path:
    """Table 8.10 (§8.2.5) of ``cfg.table``'s models: seconds per epoch and the training loss
    after 50 epochs against the last, from the ``run.json`` of each model's runs
    (``{model: [run.json, ...]}``), beside the thesis's numbers."""
    from meshae.studies.convergence import convergence_summary
    from meshae.studies.tables import write_table

    check_config(cfg)
    unknown = sorted(set(runs) - set(cfg.table.models))
    if unknown:
        raise ConfigError(f"table {cfg.table.name}: runs of models {unknown} not in table.models {list(cfg.table.models)}")
    frame = convergence_summary({model: runs[model] for model in cfg.table.models if model in runs},
                                thesis_table=cfg.table.thesis_table or "", setting=cfg.dataset.name)
    notes = list(cfg.table.notes) + [f"runs: {sum(len(paths) for paths in runs.values())}"]
    _, md_path = write_table(frame, cfg.paths.tables, cfg.table.name, title=cfg.table.title, notes=notes)
    log.info("wrote %s", md_path)
    return md_path


def _write_figure(path: Path, make) -> Path | None:
    """Save the figure ``make()`` returns as PNG at ``path`` (atomically), or log why not and
    return None: a figure is a view of results already written, and a plotting failure must not
    cost the run whose numbers it shows."""
    try:
        from meshae.viz.figures import save_figure

        return save_figure(make(), path)
    except Exception:  # noqa: BLE001 - any failure of a figure is reported, and the step goes on
        log.exception("could not draw %s", path)
        return None


def _table_bars(cfg: DictConfig, frame, title: str):
    from meshae.viz.figures import table_bar_figure

    scale = f" x{cfg.table.scale:g}" if cfg.table.scale != 1 else ""
    return table_bar_figure(frame, title=title, value_label=f"RecErr (eq. 8.1){scale}")


def _loss_curve(cfg: DictConfig, histories: Mapping[str, Sequence[Mapping[str, float]]], test_curves=None):
    from meshae.viz.figures import loss_curve_figure

    return loss_curve_figure(histories, title=f"{cfg.model.name} on {cfg.dataset.name}, seed {cfg.train.seed}",
                             test_curves=test_curves)


def _joint_embedding_figure(cfg: DictConfig, model, members, out_dir: Path, device: str) -> Path | None:
    """Fig. 8.21: every frame of every sequence in one 2-D PCA of the joint embedding
    (``figures/joint_embedding.png``; the 2-D points beside it in ``joint_embedding.npz``)."""
    import numpy as np

    from meshae.studies.embeddings import joint_pca, sequence_embeddings
    from meshae.viz.figures import embedding_figure

    codes = sequence_embeddings(model, members, device=device, batch_size=cfg.model.eval_batch_size)
    points, explained = joint_pca(codes)
    _save_embeddings(out_dir / "joint_embedding.npz", points)
    masks = {}
    for member in members:
        masks[member.name] = np.zeros(len(member.sequence.vertices), bool)
        masks[member.name][member.sequence.indices("train")] = True
    runs = {m.name: np.asarray(m.sequence.attributes["simulation"]) for m in members
            if "simulation" in (m.sequence.attributes or {})}  # BEAMS: one line per simulation
    title = f"{cfg.model.name} on {cfg.dataset.name}, seed {cfg.train.seed}: joint 2-D PCA of the codes (Fig. 8.21)"
    return _write_figure(out_dir / "joint_embedding.png",
                         lambda: embedding_figure(points, title=title, explained=explained, train_masks=masks,
                                                  runs=runs or None))


def _error_maps(cfg: DictConfig, dataset, models, members, per_shape, out_dir: Path, device: str) -> list[Path]:
    """``<out_dir>/error_map_<sequence>.png`` per evaluated connectivity: ground truth,
    reconstruction and per-vertex error of its median and its worst test shape (by RecErr).

    Only those two frames are reconstructed again (the evaluation's pass keeps no
    reconstructions). Shapes joined across sequences (``dataset.shape_key``) have no single
    mesh to draw and get no error map.
    """
    import numpy as np

    from meshae.viz.figures import error_map_figure, median_and_worst
    from meshae.viz.render import camera_for

    if "frame" not in per_shape.columns:
        log.info("no error maps: shapes are joined across sequences (dataset.shape_key)")
        return []
    by_name = {member.name: member for member in members}
    camera = camera_for(dataset.loader)  # ``dataset``: the evaluated one (cfg.evaluate.dataset or the run's)
    written = []
    picks = median_and_worst(per_shape, by="sequence")
    for name, chosen in picks.groupby("sequence", sort=False):
        member = by_name[name]
        frames = chosen["frame"].to_numpy(dtype=np.int64)
        truths = member.sequence.vertices[frames].astype(np.float64)

        def make(member=member, chosen=chosen, frames=frames, truths=truths):
            reconstructions = _reconstruct_frames(models.model_for(member.name), member, frames,
                                                  device, cfg.model.eval_batch_size)
            labels = [f"{pick}: {label}" for pick, label in zip(chosen["pick"], chosen["frame_label"])]
            title = (f"{cfg.model.name} (seed {cfg.train.seed}) on {dataset.name}: "
                     f"{chosen['connectivity'].iloc[0]}, median and worst test shape")
            return error_map_figure(list(truths), list(reconstructions), member.sequence.faces, camera=camera,
                                    labels=labels, title=title)

        path = _write_figure(out_dir / f"error_map_{name}.png", make)
        if path is not None:
            written.append(path)
    return written


def _reconstruct_frames(model, member, frames, device: str, batch_size: int):
    """Reconstructions of the member's frames ``frames`` on its irregular mesh (what
    :func:`meshae.studies.reconstruction.reconstruct_irregular` gives for a whole split)."""
    import numpy as np

    from meshae.studies.reconstruction import reconstruct

    irregular = member.sequence.vertices[frames]
    if model.input_kind == "irregular":
        inputs = irregular
    else:
        inputs = member.semiregular.from_irregular(irregular.astype(np.float64)).astype(np.float32)
    outputs = reconstruct(model, inputs, batch_size=batch_size, device=device, key=member.name)
    return member.to_irregular(outputs, model.input_kind)


def _save_embeddings(path: Path, embeddings: Mapping[str, Any]) -> Path:
    """``embeddings.npz``: one ``(T', hr)`` array per sequence (the embedding studies read it)."""
    import numpy as np

    from meshae.utils.atomic import atomic_path

    with atomic_path(path) as tmp:
        with open(tmp, "wb") as handle:
            np.savez_compressed(handle, **{name: np.asarray(values) for name, values in embeddings.items()})
    return path


def _check_eval_dir_holds_no_other_config(eval_dir: Path, train_hash: str, evaluate_hash: str) -> None:
    """Refuse to overwrite another configuration's evaluation: ``paths.eval_dir`` names table,
    dataset, model and seed but not the config, so an evaluation run by hand with an override
    (``model.train.batch_size=4``) would silently replace the table's summary. Snakemake deletes a
    job's outputs before it reruns one, so its re-evaluations never meet an old summary here."""
    summary_path = eval_dir / "summary.json"
    if not summary_path.exists():
        return
    old = json.loads(summary_path.read_text())
    held = (old.get("config_hash"), old.get("evaluate_hash", evaluate_hash))
    if held != (train_hash, evaluate_hash):
        raise ValueError(
            f"{summary_path} holds the evaluation of config {held[0]} (evaluate {held[1]}), not of this "
            f"run's {train_hash} (evaluate {evaluate_hash}): delete it to replace it, or set "
            "paths.eval_dir=<another folder> to keep both")


def _test_config(cfg: DictConfig) -> tuple[DictConfig, str]:
    """The config whose dataset is evaluated, and the column suffix (``_from_<train dataset>``)."""
    from meshae.run.config import compose_config

    test = cfg.evaluate.dataset
    if not test or test == cfg.dataset.name:
        return cfg, ""
    test_cfg = compose_config([f"dataset={test}", f"paths.results={cfg.paths.results}", f"model={cfg.model.name}"])
    return test_cfg, f"_from_{cfg.dataset.name}"


def summary_paths(cfg: DictConfig, overrides: Sequence[str] = ()) -> list[Path]:
    """``summary.json`` of every run of ``cfg.table`` (:func:`meshae.run.config.run_plan`).

    The plan is composed afresh from the experiment file with ``overrides`` and this config's
    ``paths.results`` (the only other value the paths depend on).
    """
    from meshae.run.config import run_plan

    plan = run_plan(cfg.table.name, [f"paths.results={cfg.paths.results}", *overrides])
    return [Path(spec.eval_dir) / "summary.json" for spec in plan]


def _evaluated_summaries(cfg: DictConfig, files: Sequence[Path]) -> tuple[list[Path], str, str, list[str]]:
    """The summaries a table is built from, its file name, title and notes on missing runs: all of
    them (a missing one is an error) or, with ``table.partial``, those evaluated so far."""
    missing = [str(p) for p in files if not p.exists()]
    if not cfg.table.partial:
        if missing:
            raise FileNotFoundError(f"table {cfg.table.name}: evaluations missing: {missing[:5]}"
                                    f"{' ...' if len(missing) > 5 else ''} "
                                    "(table.partial=true builds the table of the runs evaluated so far)")
        return list(files), cfg.table.name, cfg.table.title, []
    if len(missing) == len(files):
        raise FileNotFoundError(f"table {cfg.table.name}: none of its {len(files)} runs is evaluated yet")
    title = f"PARTIAL ({len(files) - len(missing)} of {len(files)} runs): {cfg.table.title or cfg.table.name}"
    gaps = [f"not evaluated yet ({len(missing)}): " + ", ".join(missing)] if missing else []
    return [p for p in files if p.exists()], f"{cfg.table.name}_partial", title, gaps


def table_step(cfg: DictConfig, summaries: Sequence[str | Path] | None = None, overrides: Sequence[str] = ()) -> Path:
    """Assemble ``<paths.tables>/<table>.csv`` and ``.md`` from the runs' ``summary.json``.

    ``summaries`` default to those of the table's run plan composed with ``overrides``
    (the command line's, minus the experiment choice). With ``table.partial`` the table of the
    runs evaluated so far is written as ``<table>_partial``, its title and notes saying which runs
    it lacks; without it a missing evaluation is an error.
    """
    from meshae.studies.tables import assemble_table, write_table

    check_config(cfg)
    files = [Path(p) for p in (summaries if summaries is not None else summary_paths(cfg, overrides))]
    files, name, title, gaps = _evaluated_summaries(cfg, files)
    records = [json.loads(p.read_text()) for p in files]
    columns = list(cfg.table.columns) or list(cfg.table.datasets)
    thesis_columns = dict(cfg.table.thesis_columns)
    if cfg.table.thesis_table is None:
        thesis_columns = {column: None for column in columns}
    frame = assemble_table(
        records, table=cfg.table.thesis_table or "", columns=columns, models=list(cfg.table.models),
        thesis_columns=thesis_columns, scale=cfg.table.scale, include_thesis_models=cfg.table.include_thesis_models,
    )
    seeds = {model: sorted({r["seed"] for r in records if r["model"] == model}) for model in cfg.table.models}
    notes = list(cfg.table.notes) + [
        f"seeds per model: {seeds} (a seed-independent model, e.g. the closed-form PCA, runs once: std 0 by construction)",
        f"runs: {len(records)}; MLflow experiment: {cfg.tracking.experiment}",
        *gaps,
    ]
    _, md_path = write_table(frame, cfg.paths.tables, name, title=title, notes=notes)
    _write_figure(Path(cfg.paths.tables) / f"{name}.png", lambda: _table_bars(cfg, frame, title))
    tracker = make_tracker(cfg)
    if tracker.enabled and not cfg.table.partial:  # the experiment's description shows the table (its title line is the description's)
        body = "\n".join(line for line in md_path.read_text().splitlines() if not line.startswith("# "))
        try:
            tracker.describe_experiment(f"### Table (built {time.strftime('%Y-%m-%d %H:%M')})\n\n{body.strip()}")
        except Exception:  # noqa: BLE001 - the table is written; its copy in MLflow is a convenience
            log.exception("could not copy table %s into the description of MLflow experiment %s",
                          cfg.table.name, cfg.tracking.experiment)
    log.info("wrote %s", md_path)
    return md_path
