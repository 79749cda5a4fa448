"""MLflow tracking for the entry points: one experiment per thesis table, one run per
(model, dataset, seed); params = the resolved config, metrics per epoch and final, artifacts
= checkpoint, per-shape error CSV, resolved config.

The default store is an embedded SQLite file, ``sqlite:///<paths.results>/mlflow.db`` (no
server); ``tracking.uri`` points anywhere else. Concurrent jobs (Snakemake ``-c2``) share the
file, which raises two hazards handled here:

* MLflow creates and migrates the schema on the first connection to a new database; two
  processes doing so at once collide. :func:`open_client` therefore makes the first
  connection — and experiment creation — while holding an inter-process file lock
  (``mlflow.db.lock``, :mod:`filelock`).
* SQLite admits one writer at a time; a busy database answers "database is locked".
  Every write goes through :func:`with_retry`, which retries such errors with exponential
  backoff and jitter.

``mlflow`` takes seconds to import, so it is imported lazily, only in this module.
"""

from __future__ import annotations

import logging
import random
import time
from pathlib import Path
from typing import Any, Callable, Mapping, TypeVar

from filelock import FileLock

__all__ = ["default_tracking_uri", "sqlite_path", "with_retry", "open_client", "Tracker"]

log = logging.getLogger(__name__)
T = TypeVar("T")
_TRANSIENT = ("database is locked", "database table is locked", "OperationalError", "unable to open database")
_PARAM_LIMIT = 6000  # MLflow's maximum param value length


def default_tracking_uri(results_dir: str | Path) -> str:
    """``sqlite:///<absolute results dir>/mlflow.db``."""
    return f"sqlite:///{(Path(results_dir).resolve() / 'mlflow.db').as_posix()}"


def sqlite_path(uri: str) -> Path | None:
    """The database file of a ``sqlite:///`` URI, else None."""
    prefix = "sqlite:///"
    return Path(uri[len(prefix):].split("?", 1)[0]) if uri.startswith(prefix) else None


def _is_transient(error: BaseException) -> bool:
    text = f"{type(error).__name__}: {error}"
    cause = error.__cause__ or error.__context__
    if cause is not None:
        text += f" {type(cause).__name__}: {cause}"
    return any(marker in text for marker in _TRANSIENT)


def with_retry(action: Callable[[], T], what: str, attempts: int = 10, base_delay: float = 0.1) -> T:
    """Run ``action``; retry transient SQLite errors with exponential backoff (max ~1 min total)."""
    for attempt in range(1, attempts + 1):
        try:
            return action()
        except Exception as error:  # MLflow wraps sqlalchemy errors in MlflowException
            if attempt == attempts or not _is_transient(error):
                raise
            delay = min(base_delay * 2 ** (attempt - 1), 10.0) * (0.5 + random.random())
            log.warning("MLflow %s: %s; retry %d/%d in %.2f s", what, str(error).splitlines()[0], attempt, attempts, delay)
            time.sleep(delay)
    raise AssertionError("unreachable")


def open_client(uri: str):
    """An ``MlflowClient`` whose store exists and is migrated (first connection under a file lock)."""
    from mlflow.tracking import MlflowClient

    db = sqlite_path(uri)
    if db is None:
        return MlflowClient(tracking_uri=uri)
    db.parent.mkdir(parents=True, exist_ok=True)
    with FileLock(str(db) + ".lock", timeout=300):
        client = with_retry(lambda: MlflowClient(tracking_uri=uri), "connect")
        with_retry(lambda: client.search_experiments(max_results=1), "initialize store")
    return client


def _get_or_create_experiment(client, uri: str, name: str, artifact_root: Path | None) -> str:
    def lookup() -> str | None:
        found = client.get_experiment_by_name(name)
        return None if found is None else found.experiment_id

    existing = with_retry(lookup, "get experiment")
    if existing is not None:
        return existing
    db = sqlite_path(uri)
    lock = FileLock(str(db) + ".lock", timeout=300) if db is not None else None
    if lock is not None:
        lock.acquire()
    try:
        existing = with_retry(lookup, "get experiment")
        if existing is not None:
            return existing
        location = None if artifact_root is None else (artifact_root / name).resolve().as_uri()
        return with_retry(lambda: client.create_experiment(name, artifact_location=location), "create experiment")
    finally:
        if lock is not None:
            lock.release()


class Tracker:
    """A thin, retrying wrapper of one MLflow run (or a no-op when ``enabled`` is false).

    Args:
        uri: tracking URI.
        experiment: experiment name (the thesis table).
        artifact_root: where a new experiment keeps artifacts (for a local SQLite store:
            ``<results>/mlartifacts``); None lets the server decide.
        enabled: False turns every method into a no-op (``tracking.enabled=false``).
    """

    def __init__(self, uri: str, experiment: str, artifact_root: str | Path | None = None, enabled: bool = True):
        self.uri, self.experiment, self.enabled = uri, experiment, enabled
        self.artifact_root = None if artifact_root is None else Path(artifact_root)
        self.run_id: str | None = None
        self._client = None

    @property
    def client(self):
        if self._client is None:
            self._client = open_client(self.uri)
        return self._client

    def start(self, run_name: str, tags: Mapping[str, str] | None = None, run_id: str | None = None) -> str | None:
        """Open a new run, or continue ``run_id`` (resumed training, the evaluate step)."""
        if not self.enabled:
            return None
        if run_id is not None:
            run = with_retry(lambda: self.client.get_run(run_id), "get run")
            self.run_id = run.info.run_id
            with_retry(lambda: self.client.update_run(self.run_id, status="RUNNING"), "reopen run")
        else:
            experiment_id = _get_or_create_experiment(self.client, self.uri, self.experiment, self.artifact_root)
            run = with_retry(lambda: self.client.create_run(experiment_id, run_name=run_name, tags=dict(tags or {})),
                             "create run")
            self.run_id = run.info.run_id
        return self.run_id

    def log_params(self, params: Mapping[str, Any]) -> None:
        if not self.enabled:
            return
        from mlflow.entities import Param

        existing = with_retry(lambda: self.client.get_run(self.run_id), "get run").data.params
        items = [Param(key, str(value)[:_PARAM_LIMIT]) for key, value in params.items() if key not in existing]
        for start in range(0, len(items), 100):  # MLflow takes at most 100 params per batch
            chunk = items[start : start + 100]
            with_retry(lambda: self.client.log_batch(self.run_id, params=chunk), "log params")

    def log_metrics(self, metrics: Mapping[str, float], step: int = 0) -> None:
        if not self.enabled or not metrics:
            return
        from mlflow.entities import Metric

        stamp = int(time.time() * 1000)
        items = [Metric(key, float(value), stamp, int(step)) for key, value in metrics.items()]
        with_retry(lambda: self.client.log_batch(self.run_id, metrics=items), "log metrics")

    def set_tags(self, tags: Mapping[str, str]) -> None:
        if not self.enabled:
            return
        for key, value in tags.items():
            with_retry(lambda: self.client.set_tag(self.run_id, key, str(value)), "set tag")

    def log_artifact(self, path: str | Path, artifact_path: str | None = None) -> None:
        if not self.enabled:
            return
        with_retry(lambda: self.client.log_artifact(self.run_id, str(path), artifact_path), "log artifact")

    def end(self, status: str = "FINISHED") -> None:
        if not self.enabled or self.run_id is None:
            return
        with_retry(lambda: self.client.set_terminated(self.run_id, status=status), "end run")

    def epoch_logger(self, prefix: str = "") -> Callable[[int, Mapping[str, float]], None]:
        """A training-loop callback that logs each epoch's metrics (names ``<metric>/<prefix>``)."""

        def log_epoch(epoch: int, metrics: Mapping[str, float]) -> None:
            named = {f"{key}/{prefix}" if prefix else key: value for key, value in metrics.items()}
            self.log_metrics(named, step=epoch)

        return log_epoch
