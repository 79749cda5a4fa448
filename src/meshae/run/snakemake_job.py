"""The body of the workflow's thin scripts (``workflow/scripts/<stage>.py``).

A Snakemake job of stage ``prepare`` / ``prepare_sr`` / ``train`` / ``evaluate`` / ``table`` /
``convergence_table`` composes its config from the job's wildcards, threads and the workflow's
``config["overrides"]`` — the same composition as the console scripts — and runs the stage's
function of :mod:`meshae.run.steps`, with everything it prints or logs going to the job's log file.
"""

from __future__ import annotations

import contextlib
import logging
import sys
from pathlib import Path
from typing import Any, Iterator, Mapping

__all__ = ["job_logging", "job_threads", "job_scope", "job_overrides", "run_job"]

STAGES = ("prepare", "prepare_sr", "train", "evaluate", "table", "convergence_table")


def job_overrides(stage: str, wildcards: Any, threads: int, workflow_config: dict, params: Any = None) -> list[str]:
    """Hydra overrides of one job: the wildcards name experiment, dataset, model, seed; a train
    job's wildcards name the run by its hash, and its params the table and seed that plan it."""
    if stage not in STAGES:
        raise ValueError(f"stage must be one of {STAGES}, got {stage!r}")
    overrides = [f"paths.results={workflow_config['results'].rstrip('/')}"]
    names = dict(wildcards.items()) if hasattr(wildcards, "items") else dict(wildcards)
    extra = dict(params.items()) if hasattr(params, "items") else dict(params or {})
    for key in ("table", "seed"):
        if key in extra and key not in names:
            names[key] = extra[key]
    if "table" in names:
        overrides.append(f"experiment={names['table']}")
    if "dataset" in names:
        overrides.append(f"dataset={names['dataset']}")
    if "model" in names:
        overrides.append(f"model={names['model']}")
    if "seed" in names:
        overrides.append(f"train.seed={names['seed']}")
    if "test" in names:
        overrides.append(f"evaluate.dataset={names['test']}")
    if stage in ("train", "evaluate"):
        overrides += [f"train.threads={threads}", "train.progress=false"]
    return overrides + list(workflow_config.get("overrides", []))


def recorded_table(run_json: str | Path) -> str | None:
    """The table a finished training run was composed from, as its ``run.json`` records it
    (``table``; runs written before it was recorded: their MLflow ``experiment``, which defaults to
    the table's name), or None where there is no readable record."""
    import json

    try:
        info = json.loads(Path(run_json).read_text())
    except (OSError, ValueError):
        return None
    table = info.get("table", info.get("experiment")) if isinstance(info, dict) else None
    return table if isinstance(table, str) else None


def densest_curve_table(test_every: Mapping[str, int]) -> str:
    """Of the tables that plan one run, ``{table: train.test_every}`` in the DAG's order, the one a
    new run is trained under: the first with the densest test curve (the smallest positive
    ``test_every``), else the first. ``test_every`` stays out of the run's hash (a cosmetic), so
    without this a table that asks for the curve (``table_8_8_horse_thesis_setting``) would train
    its run under one that sorts first and asks for none (``table_8_8``), and get no curve."""
    if not test_every:
        raise ValueError("no table plans the run")
    asking = [table for table, every in test_every.items() if every > 0]
    return min(asking, key=lambda table: test_every[table]) if asking else next(iter(test_every))


def train_table(planned: str, tables: list[str], run_json: str | Path) -> str:
    """The table a train job composes its config from. A run shared by several tables (the same
    config hash) keeps the one it was trained under while that table still plans it; otherwise the
    planned one (:func:`densest_curve_table`'s choice). The table is a param of the job, so without this
    a new experiment that shares a run and sorts first would change the param and retrain it."""
    recorded = recorded_table(run_json)
    return recorded if recorded in tables else planned


def _check_run_key(cfg: Any, wildcards: Any) -> None:
    from meshae.run.config import run_key

    if run_key(cfg) != wildcards.run:
        sys.exit(f"train: the job composed run {run_key(cfg)}, but its output names {wildcards.run} "
                 "(the config changed while the workflow ran?)")


@contextlib.contextmanager
def job_logging(path: str | None) -> Iterator[None]:
    """Send prints, warnings and log records of a job to its log file (``None``: leave them)."""
    if path is None:
        yield
        return
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a", buffering=1) as handle, contextlib.redirect_stdout(handle), contextlib.redirect_stderr(handle):
        logging.basicConfig(stream=handle, level=logging.INFO, force=True,
                            format="%(asctime)s %(levelname)s %(name)s: %(message)s")
        yield


@contextlib.contextmanager
def job_threads(threads: int) -> Iterator[None]:
    """NumPy's / SciPy's BLAS limited to the job's declared ``threads`` while it runs: Snakemake
    schedules jobs by them, and OpenBLAS otherwise starts one thread per core in every job (two
    jobs of one thread each on two cores spin four BLAS threads). torch's threads are set by the
    stage from ``train.threads``, which the job's overrides give the same value."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=max(1, int(threads)), user_api="blas"):
        yield


@contextlib.contextmanager
def job_scope(smk: Any) -> Iterator[None]:
    """What every Snakemake job of the package runs in: its log file (:func:`job_logging`) and
    BLAS limited to its declared threads (:func:`job_threads`)."""
    with job_logging(smk.log[0] if len(smk.log) else None), job_threads(smk.threads):
        yield


def run_job(smk: Any, stage: str) -> None:
    """Run ``stage`` for the Snakemake job object ``smk`` (the ``snakemake`` of a script)."""
    from meshae.run.config import compose_config
    from meshae.run import steps

    with job_scope(smk):
        overrides = job_overrides(stage, smk.wildcards, smk.threads, smk.config, smk.params)
        logging.getLogger("meshae").info("%s: overrides %s", stage, overrides)
        cfg = compose_config(overrides)
        if stage == "train":
            _check_run_key(cfg, smk.wildcards)
        try:
            if stage == "table":
                steps.table_step(cfg, summaries=list(smk.input))
            elif stage == "convergence_table":  # inputs named by model: each seed's run.json
                steps.convergence_table_step(cfg, runs={model: list(paths) for model, paths in smk.input.items()})
            elif stage == "prepare_sr":
                # the rule names its inputs: "prepared" and one remeshing per sequence name
                steps.prepare_sr_step(cfg, remeshings={k: v for k, v in smk.input.items() if k != "prepared"})
            else:
                getattr(steps, f"{stage}_step")(cfg)
        except Exception:
            logging.getLogger("meshae").exception("%s failed", stage)
            raise
    for output in smk.output:
        if not Path(output).exists():
            sys.exit(f"{stage}: expected output {output} was not written (config paths and rule outputs disagree)")
