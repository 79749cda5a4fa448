"""MLflow tracking for the entry points: one experiment per thesis table, one run per
(model, dataset, seed); params = the resolved config, metrics per epoch and final, artifacts
= checkpoint, per-shape error CSV, figures, resolved config.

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

What the MLflow UI shows (the UI command is in the README, section "MLflow"):

* **Relocatable artifacts.** An experiment of a SQLite store keeps its artifacts at the
  *proxied* location ``mlflow-artifacts:/<experiment>`` — a path relative to the artifact
  store, not an absolute ``file://`` URI — and the files at ``<store dir>/mlartifacts/<experiment>/
  <run id>/artifacts/``. ``mlflow ui`` serves such locations from ``--artifacts-destination``
  (default ``./mlartifacts``), so a moved or copied ``results/`` keeps its artifacts. Without a
  server, :func:`open_client` registers a resolver that maps them to the ``mlartifacts/`` folder
  beside the SQLite file (writes from the pipeline's jobs, reads from Python).
  :func:`make_relocatable` rewrites older stores' absolute ``file://`` locations (run once per
  store by :func:`open_client`).
* **Descriptions.** Experiments and runs carry a description (the tag ``mlflow.note.content``,
  rendered as Markdown) and experiments the tag ``mlflow.experimentKind =
  custom_model_development`` (the classic model-training view; see :data:`CLASSIC_KIND`).
* **A runs table with the RecErr columns.** MLflow's default runs table shows no metric; each
  experiment carries a saved view (:data:`VIEW_TAG` + :data:`VIEW_KEY`, the UI's "Views" menu)
  whose columns the evaluations extend (:meth:`Tracker.add_view_columns`), linked from the
  experiment's description (:func:`runs_view_link`).
* **No empty "Default" experiment.** MLflow creates experiment 0 ("Default", artifacts in the
  working directory's ``mlruns/``) in every new store; :func:`open_client` deletes it while
  it has no runs (soft delete: hidden in the UI, not re-created).

``mlflow`` takes seconds to import, so it is imported lazily, only in this module.
"""

from __future__ import annotations

import json
import logging
import random
import sqlite3
import time
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence, TypeVar
from urllib.parse import quote, unquote, urlparse

from filelock import FileLock

__all__ = ["default_tracking_uri", "sqlite_path", "local_artifact_root", "with_retry", "open_client",
           "make_relocatable", "view_column", "runs_view_link", "Tracker", "NOTE_TAG", "KIND_TAG", "CLASSIC_KIND",
           "ARTIFACTS_DIR", "VIEW_KEY", "VIEW_TAG"]

log = logging.getLogger(__name__)
T = TypeVar("T")
_TRANSIENT = ("database is locked", "database table is locked", "OperationalError", "unable to open database")
_PARAM_LIMIT = 6000  # MLflow's maximum param value length
_TAG_LIMIT = 8000  # MLflow's maximum run tag value length (descriptions are cut to it)
_EXPERIMENT_TAG_LIMIT = 20000  # ... and experiment tag value length

NOTE_TAG = "mlflow.note.content"  # an experiment's or a run's description (Markdown) in the UI
KIND_TAG = "mlflow.experimentKind"
# The kind of the classic model-training view. MLflow 3.x UIs up to the workflow selector
# open an experiment tagged so on its runs; 3.18's UI ignores the tag: its sidebar switch
# "GenAI apps & agents | Machine learning" (remembered in the browser's local storage
# ``mlflow.workflowType``, default GenAI) or the URL parameter ``workflowType=machine_learning``
# decides for every experiment. The README's UI link carries that parameter.
CLASSIC_KIND = "custom_model_development"
ARTIFACTS_DIR = "mlartifacts"  # beside the SQLite file; = ``mlflow ui``'s default --artifacts-destination
_PROXY_SCHEME = "mlflow-artifacts"
# A saved view of an experiment's runs table (the UI's "Views" menu; the link ``viewStateShareKey=<key>``
# opens it): the experiment tag ``mlflow.sharedViewState.<key>``, an envelope {name, createdAt,
# updatedAt, state} whose ``state`` is the JSON of the table's UI state (``selectedColumns``, ...).
# MLflow's default table shows no metric; this view shows the RecErr columns.
VIEW_TAG = "mlflow.sharedViewState."
VIEW_KEY = "recerr"
VIEW_NAME = "RecErr"
_VIEW_HEAD = ("tags.`model`", "tags.`dataset`", "tags.`seed`")
_VIEW_TAIL = ("metrics.`train_seconds`", "metrics.`parameters`")
_prepared_stores: set[str] = set()


def default_tracking_uri(results_dir: str | Path) -> str:
    """``sqlite:///<absolute results dir>/mlflow.db``."""
    return f"sqlite:///{(Path(results_dir).resolve() / 'mlflow.db').as_posix()}"


def sqlite_path(uri: str) -> Path | None:
    """The database file of a ``sqlite:///`` URI, else None."""
    prefix = "sqlite:///"
    return Path(uri[len(prefix):].split("?", 1)[0]) if uri.startswith(prefix) else None


def local_artifact_root(uri: str) -> Path | None:
    """Where a SQLite store keeps its (proxied) artifacts: ``<store dir>/mlartifacts``; else None."""
    db = sqlite_path(uri)
    return None if db is None else db.parent / ARTIFACTS_DIR


def view_column(kind: str, name: str) -> str:
    """A runs-table column of the MLflow UI: ``view_column("metrics", "rec_err_mean_x100/syn")``
    = ``metrics.`rec_err_mean_x100/syn```` (kinds: attributes, params, metrics, tags)."""
    return f"{kind}.`{name}`"


def runs_view_link(experiment_id: str, key: str = VIEW_KEY) -> str:
    """The UI route (after ``http://host:port/``) of an experiment's runs table in the saved view
    ``key``, in the classic "Model training" view."""
    return f"#/experiments/{experiment_id}/runs?viewStateShareKey={key}&workflowType=machine_learning"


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


def _proxied_artifact_repository(artifact_uri: str, tracking_uri: str | None = None, registry_uri: str | None = None):
    """The artifact repository of an ``mlflow-artifacts:`` URI: MLflow's own (through the
    tracking server) for an HTTP tracking URI; for a SQLite store the folder that ``mlflow ui``
    serves it from, ``<store dir>/mlartifacts/<path>``."""
    import mlflow
    from mlflow.store.artifact.local_artifact_repo import LocalArtifactRepository
    from mlflow.store.artifact.mlflow_artifacts_repo import MlflowArtifactsRepository

    root = local_artifact_root(tracking_uri or mlflow.get_tracking_uri())
    if root is None:
        return MlflowArtifactsRepository(artifact_uri, tracking_uri=tracking_uri, registry_uri=registry_uri)
    root = root.resolve()
    path = (root / unquote(urlparse(artifact_uri).path).lstrip("/")).resolve()
    if path != root and root not in path.parents:
        raise ValueError(f"{artifact_uri}: leaves the artifact store {root}")
    return LocalArtifactRepository(path.as_uri(), tracking_uri=tracking_uri, registry_uri=registry_uri)


def _register_proxied_artifacts() -> None:
    from mlflow.store.artifact.artifact_repository_registry import _artifact_repository_registry

    _artifact_repository_registry.register(_PROXY_SCHEME, _proxied_artifact_repository)


def make_relocatable(uri: str) -> int:
    """Rewrite a SQLite store's absolute ``file://<store dir>/mlartifacts/...`` artifact locations
    (experiments and runs of older versions) to the relative ``mlflow-artifacts:/...``; the
    number of rows changed. The files stay where they are; locations elsewhere are left alone."""
    db = sqlite_path(uri)
    if db is None or not db.exists():
        return 0
    prefix = local_artifact_root(uri).resolve().as_uri().rstrip("/") + "/"
    pattern = prefix.replace("\\", "\\\\").replace("%", "\\%").replace("_", "\\_") + "%"
    changed = 0
    with sqlite3.connect(db, timeout=60) as connection:
        for table, column in (("experiments", "artifact_location"), ("runs", "artifact_uri")):
            cursor = connection.execute(
                f"UPDATE {table} SET {column} = ? || substr({column}, ?) WHERE {column} LIKE ? ESCAPE '\\'",
                (f"{_PROXY_SCHEME}:/", len(prefix) + 1, pattern))
            changed += cursor.rowcount
    connection.close()
    if changed:
        log.info("MLflow store %s: %d artifact locations made relative (%s:/...)", db, changed, _PROXY_SCHEME)
    return changed


def _hide_default_experiment(client) -> None:
    """Delete experiment 0 ("Default") while it is active and has no runs."""
    from mlflow.entities import ViewType

    try:
        default = client.get_experiment("0")
    except Exception:  # noqa: BLE001 - a store without experiment 0
        return
    if default is None or default.lifecycle_stage != "active":
        return
    if client.search_runs(["0"], run_view_type=ViewType.ALL, max_results=1):
        return
    with_retry(lambda: client.delete_experiment("0"), "delete the empty Default experiment")


def open_client(uri: str):
    """An ``MlflowClient`` whose store exists and is migrated (first connection under a file lock);
    a SQLite store is also made relocatable (:func:`make_relocatable`) and loses its empty
    "Default" experiment, once per process."""
    from mlflow.tracking import MlflowClient

    _register_proxied_artifacts()
    db = sqlite_path(uri)
    if db is None:
        return MlflowClient(tracking_uri=uri)
    db.parent.mkdir(parents=True, exist_ok=True)
    with FileLock(str(db) + ".lock", timeout=300):
        client = with_retry(lambda: MlflowClient(tracking_uri=uri), "connect")
        with_retry(lambda: client.search_experiments(max_results=1), "initialize store")
        if uri not in _prepared_stores:
            try:
                with_retry(lambda: make_relocatable(uri), "make artifact locations relative")
            except sqlite3.Error as error:  # another MLflow schema: leave the locations as they are
                log.warning("MLflow store %s: artifact locations not rewritten (%s)", db, error)
            _hide_default_experiment(client)
            _prepared_stores.add(uri)
    return client


def _get_or_create_experiment(client, uri: str, name: str, artifact_root: Path | None,
                              tags: Mapping[str, str] | None = None) -> str:
    """The id of experiment ``name``, created if absent — for a local store (``artifact_root``
    given) with the relocatable location ``mlflow-artifacts:/<name>``. ``tags`` are set on a
    new experiment, and on an existing one where they differ."""
    tags = {key: str(value)[:_EXPERIMENT_TAG_LIMIT] for key, value in (tags or {}).items()}

    def lookup():
        return client.get_experiment_by_name(name)

    existing = with_retry(lookup, "get experiment")
    if existing is None:
        db = sqlite_path(uri)
        lock = FileLock(str(db) + ".lock", timeout=300) if db is not None else None
        if lock is not None:
            lock.acquire()
        try:
            existing = with_retry(lookup, "get experiment")
            if existing is None:
                location = None if artifact_root is None else f"{_PROXY_SCHEME}:/{quote(name)}"
                return with_retry(lambda: client.create_experiment(name, artifact_location=location, tags=tags),
                                  "create experiment")
        finally:
            if lock is not None:
                lock.release()
    for key, value in tags.items():
        if existing.tags.get(key) == value:
            continue
        with_retry(lambda: client.set_experiment_tag(existing.experiment_id, key, value), "set experiment tag")
    return existing.experiment_id


class Tracker:
    """A thin, retrying wrapper of one MLflow run (or a no-op when ``enabled`` is false).

    Args:
        uri: tracking URI.
        experiment: experiment name (the thesis table).
        artifact_root: set (any value) for a local store: new experiments get the relocatable
            location ``mlflow-artifacts:/<experiment>``, whose files live in
            :func:`local_artifact_root` (``<results>/mlartifacts``); None lets the server decide.
        enabled: False turns every method into a no-op (``tracking.enabled=false``).
        description: the experiment's description (Markdown; tag ``mlflow.note.content``).
    """

    def __init__(self, uri: str, experiment: str, artifact_root: str | Path | None = None, enabled: bool = True,
                 description: str | None = None):
        self.uri, self.experiment, self.enabled = uri, experiment, enabled
        self.artifact_root = None if artifact_root is None else Path(artifact_root)
        self.description = description
        self.run_id: str | None = None
        self._client = None

    @property
    def client(self):
        if self._client is None:
            self._client = open_client(self.uri)
        return self._client

    def _note(self, experiment_id: str, appendix: str = "") -> str:
        link = (f"[**Runs table with the RecErr columns**]({runs_view_link(experiment_id)}) — on the Runs page: Views → "
                f"{VIEW_NAME}. (MLflow 3.18 opens an experiment in the view of the switch at the top left: "
                "GenAI | Model training.)")
        return "\n\n".join(part for part in (self.description, link, appendix) if part)[:_EXPERIMENT_TAG_LIMIT]

    def experiment_id(self) -> str | None:
        """The experiment's id — created if need be, with the classic-view tag, the description
        (when given) and the saved view :data:`VIEW_KEY`."""
        if not self.enabled:
            return None
        experiment_id = _get_or_create_experiment(self.client, self.uri, self.experiment, self.artifact_root,
                                                  {KIND_TAG: CLASSIC_KIND})
        tags = with_retry(lambda: self.client.get_experiment(experiment_id), "get experiment").tags
        if self.description:
            note = self._note(experiment_id)
            current = tags.get(NOTE_TAG)
            if current is None or not current.startswith(note):  # keeps an appended table
                with_retry(lambda: self.client.set_experiment_tag(experiment_id, NOTE_TAG, note), "describe experiment")
        if VIEW_TAG + VIEW_KEY not in tags:
            self._update_view(experiment_id, [])
        return experiment_id

    def _update_view(self, experiment_id: str, columns: Sequence[str], order_by: str | None = None) -> None:
        """Add ``columns`` to the saved view :data:`VIEW_KEY` (created if absent), under the store's lock."""
        db = sqlite_path(self.uri)
        lock = FileLock(str(db) + ".lock", timeout=300) if db is not None else None
        if lock is not None:
            lock.acquire()
        try:
            tags = with_retry(lambda: self.client.get_experiment(experiment_id), "get experiment").tags
            created, state = int(time.time() * 1000), {}
            if VIEW_TAG + VIEW_KEY in tags:
                try:
                    envelope = json.loads(tags[VIEW_TAG + VIEW_KEY])
                    created, state = int(envelope["createdAt"]), json.loads(envelope["state"])
                except (ValueError, KeyError, TypeError):  # edited by hand: start it afresh
                    pass
            state = state if isinstance(state, dict) else {}
            old = [str(column) for column in state.get("selectedColumns", [])]
            middle = [c for c in dict.fromkeys([*old, *columns]) if c not in _VIEW_HEAD and c not in _VIEW_TAIL]
            new_state = {**state, "selectedColumns": [*_VIEW_HEAD, *middle, *_VIEW_TAIL]}
            if order_by is not None and "orderByKey" not in state:
                new_state.update(orderByKey=order_by, orderByAsc=True)
            if VIEW_TAG + VIEW_KEY in tags and new_state == state:
                return
            value = json.dumps({"name": VIEW_NAME, "createdAt": created, "updatedAt": int(time.time() * 1000),
                                "state": json.dumps(new_state)})
            with_retry(lambda: self.client.set_experiment_tag(experiment_id, VIEW_TAG + VIEW_KEY, value), "save view")
        finally:
            if lock is not None:
                lock.release()

    def add_view_columns(self, columns: Sequence[str], order_by: str | None = None) -> None:
        """Show ``columns`` (:func:`view_column` keys) in the saved view of the current run's
        experiment; ``order_by`` sorts it (ascending) unless it is sorted already."""
        if not self.enabled or self.run_id is None:
            return
        experiment_id = with_retry(lambda: self.client.get_run(self.run_id), "get run").info.experiment_id
        self._update_view(experiment_id, list(columns), order_by)

    def start(self, run_name: str, tags: Mapping[str, str] | None = None, run_id: str | None = None) -> str | None:
        """Open a new run, or continue ``run_id`` (resumed training, the evaluate step)."""
        if not self.enabled:
            return None
        if run_id is not None:
            run = with_retry(lambda: self.client.get_run(run_id), "get run")
            self.run_id = run.info.run_id
            with_retry(lambda: self.client.update_run(self.run_id, status="RUNNING"), "reopen run")
        else:
            experiment_id = self.experiment_id()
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
            with_retry(lambda: self.client.set_tag(self.run_id, key, str(value)[:_TAG_LIMIT]), "set tag")

    def run_tags(self) -> dict[str, str]:
        """The current run's tags ({} when disabled or no run is open)."""
        if not self.enabled or self.run_id is None:
            return {}
        return dict(with_retry(lambda: self.client.get_run(self.run_id), "get run").data.tags)

    def describe_run(self, text: str) -> None:
        """Set the run's description (Markdown, shown on its page)."""
        self.set_tags({NOTE_TAG: text})

    def describe_experiment(self, appendix: str = "") -> None:
        """Set the experiment's description: ``description``, then ``appendix`` (e.g. the latest table)."""
        if not self.enabled:
            return
        experiment_id = self.experiment_id()
        text = self._note(experiment_id, appendix)
        with_retry(lambda: self.client.set_experiment_tag(experiment_id, NOTE_TAG, text), "describe experiment")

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
