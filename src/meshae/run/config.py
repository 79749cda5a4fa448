"""Composing, validating, hashing and flattening the Hydra configuration of ``conf/``.

* :func:`compose_config` — the same composition Hydra's command-line entry points do, callable
  from Python (tests, the Snakefile); errors become :class:`ConfigError` whose message carries
  the offending config path (``full_key: train.epochs``).
* :func:`config_hash` — a digest of what determines a run's result (dataset, model, train
  settings minus cosmetics); train outputs depend on it, so a changed value re-runs exactly
  the runs it affects.
* :func:`flatten` — ``{"train.lr": 0.001, ...}`` for MLflow params.
* :func:`run_plan` — the (dataset, model, seed) runs of one experiment file with their paths.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import functools
import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from omegaconf import DictConfig, OmegaConf

from meshae.paths import project_root
from meshae.run.schema import register_schemas

__all__ = [
    "run_argument_parser",
    "ConfigError",
    "config_dir",
    "compose_config",
    "to_plain",
    "config_hash",
    "flatten",
    "experiment_names",
    "dataset_available",
    "RunSpec",
    "model_input_kind",
    "run_key",
    "run_dir_of",
    "eval_dir_of",
    "run_plan",
    "table_members",
    "run_config",
]

CONF_DIR_ENV = "MESHAE_CONF_DIR"
# What each stage's result depends on: (section, keys to drop) — a changed value re-runs a stage
# only if it enters that stage's hash.
_EVALUATION_ONLY = {"dataset": ("report_by", "report_columns", "shape_key", "real_data"),
                    "model": ("eval_batch_size",)}
_COSMETIC = {"train": ("progress", "threads", "checkpoint_every", "test_every")}
STAGES = ("prepare", "train", "evaluate", "table")

class ConfigError(ValueError):
    """The configuration does not compose or does not validate; the message names the key."""


def config_dir() -> Path:
    """``conf/`` of the repository (override with ``MESHAE_CONF_DIR``)."""
    override = os.environ.get(CONF_DIR_ENV)
    return Path(override).resolve() if override else project_root() / "conf"


def _describe(error: BaseException) -> str:
    """The error and its causes, one per line (Hydra hides the key path in ``__cause__``)."""
    parts, seen = [], set()
    while error is not None and id(error) not in seen and len(parts) < 3:
        seen.add(id(error))
        if "$VALUE" not in str(error):  # OmegaConf's unformatted template of the same message
            parts.append(f"{type(error).__name__}: {error}")
        error = error.__cause__ or error.__context__
    return "\n".join(parts)


def _unknown_keys(node: Any, path: str = "") -> list[str]:
    """Keys present in a structured node but not in its dataclass (Hydra's ``+key=`` adds them)."""
    found = []
    if isinstance(node, DictConfig):
        object_type = OmegaConf.get_type(node)
        if dataclasses.is_dataclass(object_type):
            allowed = {f.name for f in dataclasses.fields(object_type)}
            found += [f"{path}{key}" for key in node.keys() if key not in allowed]
        for key in node.keys():
            if key != "hydra":
                found += _unknown_keys(node._get_node(key), f"{path}{key}.")
    return found


_CONF_DIGESTS: dict[tuple, str] = {}  # (folder, (file, mtime, size) ...) -> content digest


def conf_fingerprint(conf: Path | None = None) -> str:
    """Digest of every file under ``conf/`` (names and contents): what a composition reads.
    The contents are read again only when a file's name, size or mtime changed (1 ms, not 8)."""
    conf = config_dir() if conf is None else conf
    files = sorted(Path(root, name) for root, _, names in os.walk(conf) for name in names)
    signature = (str(conf), *((str(f), f.stat().st_mtime_ns, f.stat().st_size) for f in files))
    if signature not in _CONF_DIGESTS:
        _CONF_DIGESTS[signature] = _files_digest(conf, files, salt=str(conf))
    return _CONF_DIGESTS[signature]


def _files_digest(folder: Path, files: Iterable[Path], salt: str) -> str:
    """SHA-256 over ``salt`` and each file's path (relative to ``folder``) and bytes."""
    digest = hashlib.sha256(salt.encode())
    for path in files:
        digest.update(str(path.relative_to(folder)).encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


_COMPOSED: dict[tuple, DictConfig] = {}  # (conf fingerprint, config name, overrides) -> config


def compose_config(overrides: Sequence[str] = (), config_name: str = "config") -> DictConfig:
    """Compose ``conf/<config_name>.yaml`` with Hydra overrides and resolve it fully.

    A composition (~0.3 s, Hydra's defaults tree and merges) is memoized per process, keyed by
    the content of ``conf/`` and the overrides; each call returns its own copy, so callers may
    change it. A run plan of every experiment composes the same dataset configs many times.

    Raises:
        ConfigError: a group option, key or type is wrong (message with the config path).
    """
    key = (conf_fingerprint(), config_name, tuple(overrides))
    if key not in _COMPOSED:
        _COMPOSED[key] = _compose(overrides, config_name)
    return copy.deepcopy(_COMPOSED[key])


def _compose(overrides: Sequence[str], config_name: str) -> DictConfig:
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    register_schemas()
    if GlobalHydra.instance().is_initialized():
        GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(str(config_dir()), version_base=None, job_name="meshae"):
            cfg = compose(config_name=config_name, overrides=list(overrides))
        check_config(cfg)
    except ConfigError:
        raise
    except Exception as error:
        raise ConfigError(f"invalid configuration (overrides {list(overrides)}):\n{_describe(error)}") from None
    return cfg


def check_config(cfg: DictConfig) -> None:
    """Resolve every interpolation (type-checked by the schema) and check cross-key rules."""
    try:
        OmegaConf.to_container(cfg, resolve=True, throw_on_missing=True)
    except Exception as error:
        raise ConfigError(f"invalid configuration:\n{_describe(error)}") from None
    unknown = _unknown_keys(cfg)
    if unknown:
        raise ConfigError(f"invalid configuration: unknown keys {unknown} (not in meshae.run.schema)")
    if cfg.dataset.normalization.mode not in ("sequence", "shape", "none"):
        raise ConfigError(f"dataset.normalization.mode must be sequence|shape|none, got {cfg.dataset.normalization.mode!r}")
    if cfg.dataset.normalization.method not in ("centered", "minmax"):
        raise ConfigError(f"dataset.normalization.method must be centered|minmax, got {cfg.dataset.normalization.method!r}")
    if cfg.dataset.semiregular not in (None, "native", "remesh"):
        raise ConfigError(f"dataset.semiregular must be null, 'native' or 'remesh', got {cfg.dataset.semiregular!r}")
    if cfg.dataset.report_by not in (None, "sequence"):
        raise ConfigError(f"dataset.report_by must be null or 'sequence', got {cfg.dataset.report_by!r}")
    device = cfg.train.device
    if device not in ("auto", "cpu") and not device.startswith("cuda"):
        raise ConfigError(f"train.device must be auto|cpu|cuda[:i], got {device!r}")


def to_plain(cfg: DictConfig, sections: Iterable[str] | None = None) -> dict[str, Any]:
    """Resolved plain dict (the ``hydra`` node dropped), optionally only some sections."""
    plain = OmegaConf.to_container(cfg, resolve=True, throw_on_missing=True)
    plain.pop("hydra", None)
    if sections is not None:
        plain = {key: plain[key] for key in sections}
    return plain


def _effective_train(plain: dict) -> dict:
    """The train settings a run uses: ``train`` with ``model.train`` on top (as
    :func:`meshae.run.steps.train_settings`), less ``batch_size`` where the model batches by
    ``patches_per_batch``. Hashing these rather than the raw sections gives one run the same key
    whichever experiment composes it (a CoSMA of Table 8.2 and of Table 8.7 is one run)."""
    settings = {**plain["train"], **(plain["model"].pop("train", None) or {})}
    if plain["model"].get("patches_per_batch") is not None:
        settings.pop("batch_size", None)
    return settings


def config_hash(cfg: DictConfig, stage: str = "train", length: int = 12) -> str:
    """Digest of what determines one stage's result (so only affected stages re-run).

    * ``prepare``: ``dataset.loader`` and ``dataset.params``.
    * ``train``: dataset, model and the effective train settings (:func:`_effective_train`)
      without evaluation-only keys
      (``dataset.report_by/report_columns/shape_key``, ``model.eval_batch_size``) and without
      cosmetics (``train.progress/threads/checkpoint_every/test_every``); for a ``model.closed_form`` model
      only ``train.device`` (and the seed unless ``seed_independent``). Also the checkpoint
      fingerprint.
    * ``evaluate``: the train hash plus the evaluation-only keys.
    * ``table``: the ``table`` section.
    """
    if stage not in STAGES:
        raise ValueError(f"stage must be one of {STAGES}, got {stage!r}")
    if stage == "prepare":
        plain = to_plain(cfg, ["dataset"])["dataset"]
        plain = {"loader": plain["loader"], "params": plain["params"]}
    elif stage == "table":
        plain = to_plain(cfg, ["table"])
    else:
        plain = to_plain(cfg, ("dataset", "model", "train"))
        plain["train"] = _effective_train(plain)
        for section, keys in _COSMETIC.items():
            for key in keys:
                plain[section].pop(key, None)
        # settings that change nothing leave the hash as it was before their keys existed
        if plain["model"].get("max_vertices") is None:
            plain["model"].pop("max_vertices", None)
        if plain["model"].get("loss") == "mse":  # the baselines' default training loss
            plain["model"].pop("loss", None)
        if plain["model"].get("oracle_maps") == []:  # the CCLB-AE's estimated maps everywhere (no control)
            plain["model"].pop("oracle_maps", None)
        if plain["model"].get("patch_scale") == 1.0:  # CoSMA's unscaled patches (the thesis's input)
            plain["model"].pop("patch_scale", None)
        if [float(beta) for beta in plain["train"].get("betas", (0.9, 0.999))] == [0.9, 0.999]:
            plain["train"].pop("betas", None)  # torch's default
        if plain["train"].get("lr_decay", 1.0) == 1.0 or not plain["train"].get("lr_decay_every", 0):
            plain["train"].pop("lr_decay", None)  # a constant learning rate
            plain["train"].pop("lr_decay_every", None)
        if plain["model"].get("closed_form"):  # epochs, lr, batches do not enter a closed-form fit
            plain["train"] = {"device": plain["train"]["device"]}
            if not plain["model"].get("seed_independent"):
                plain["train"]["seed"] = cfg.train.seed
        if stage == "train":
            for section, keys in _EVALUATION_ONLY.items():
                for key in keys:
                    plain[section].pop(key, None)
        else:
            plain["evaluate"] = to_plain(cfg, ["evaluate"])["evaluate"]
    text = json.dumps(plain, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:length]


def flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"a": {"b": 1}} -> {"a.b": 1}``; lists stay values (JSON text)."""
    flat: dict[str, Any] = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping) and value:
            flat.update(flatten(value, prefix=f"{name}."))
        elif isinstance(value, (list, tuple, Mapping)):
            flat[name] = json.dumps(value)
        else:
            flat[name] = value
    return flat


def dataset_available(dataset: str, overrides: Sequence[str] = ()) -> bool:
    """Whether ``conf/dataset/<dataset>.yaml`` can be loaded here: generated datasets always,
    real ones when their folder exists (shared data folder or ``data/raw``)."""
    cfg = compose_config([f"dataset={dataset}", *overrides])
    if not cfg.dataset.real_data:
        return True
    from meshae.datasets.registry import DATASETS, default_root

    params = OmegaConf.to_container(cfg.dataset.params, resolve=True)
    if params.get("root") is not None:
        return Path(params["root"]).is_dir()
    folder = DATASETS[cfg.dataset.loader].data_folder if cfg.dataset.loader in DATASETS else None
    if folder is None:
        return True
    try:
        default_root(folder)
    except FileNotFoundError:
        return False
    return True


def experiment_names() -> list[str]:
    """The experiment files in ``conf/experiment`` (one per table)."""
    return sorted(path.stem for path in (config_dir() / "experiment").glob("*.yaml"))


@dataclass(frozen=True)
class RunSpec:
    """One (dataset, model, seed) run of an experiment and where its outputs go."""

    table: str
    dataset: str
    model: str
    seed: int
    config_hash: str  # train stage
    evaluate_hash: str
    prepare_hash: str
    prepared: str
    prepared_sr: str | None  # the SR collection the run needs (SR models), else None
    run_dir: str
    eval_dir: str
    real_data: bool
    test_dataset: str | None = None  # evaluated on another dataset (train here, test there)
    cclb_context: str | None = None  # a CCLB-AE's collection context (meshae.run.cclb_jobs.context_hash)
    test_every: int = 0  # the table's train.test_every (a cosmetic: the test curve; 0: none)

    @property
    def run_key(self) -> str:
        """The last part of ``run_dir`` (``seed<k>-<hash>``), a Snakemake wildcard."""
        return Path(self.run_dir).name

    @property
    def overrides(self) -> list[str]:
        extra = [f"evaluate.dataset={self.test_dataset}"] if self.test_dataset else []
        return [f"experiment={self.table}", f"dataset={self.dataset}", f"model={self.model}", f"train.seed={self.seed}", *extra]


def run_key(cfg: DictConfig) -> str:
    """``seed<k>-<train hash>``: names a training run by what determines its result."""
    return f"seed{int(cfg.train.seed)}-{config_hash(cfg)}"


def run_dir_of(cfg: DictConfig) -> str:
    """Where the run of ``cfg`` lives: ``paths.run_dir`` when set, else the content-addressed
    ``<results>/train/<dataset>/<model>/<run_key>`` — independent of the table, so every table
    whose runs have the same configuration (the main job's SYN table and Table 8.5, the PCA of
    Tables 8.2 and 8.6) shares one training run."""
    if cfg.paths.run_dir:
        return str(cfg.paths.run_dir)
    return f"{cfg.paths.results}/train/{cfg.dataset.name}/{cfg.model.name}/{run_key(cfg)}"


def eval_dir_of(cfg: DictConfig) -> str:
    """``paths.eval_dir``, or ``<eval_dir>/on_<dataset>`` for an evaluation on another dataset."""
    test = cfg.evaluate.dataset
    return str(cfg.paths.eval_dir) if not test or test == cfg.dataset.name else f"{cfg.paths.eval_dir}/on_{test}"


def model_input_kind(cfg: DictConfig) -> str:
    """``"irregular"`` or ``"semiregular"``: what the model of ``cfg.model.arch`` takes as input."""
    from meshae.models.base import model_class

    return model_class(cfg.model.arch).input_kind


def _cross_spec(own: RunSpec, cfg: DictConfig, test_cfg: DictConfig, needs_sr: bool) -> RunSpec:
    """The evaluation of run ``own`` on the dataset of ``test_cfg`` (train here, test there, §8.2.2)."""
    test = test_cfg.dataset.name
    if needs_sr and test_cfg.dataset.semiregular is None:
        raise ConfigError(f"table.test_on: dataset {test!r} has no SR collection for the SR model {own.model!r}")
    cfg.evaluate.dataset = test
    try:
        return dataclasses.replace(
            own, test_dataset=test, evaluate_hash=config_hash(cfg, "evaluate"), prepare_hash=config_hash(test_cfg, "prepare"),
            prepared=test_cfg.paths.prepared, prepared_sr=test_cfg.paths.prepared_sr if needs_sr else None,
            eval_dir=eval_dir_of(cfg), real_data=own.real_data or bool(test_cfg.dataset.real_data),
        )
    finally:
        cfg.evaluate.dataset = None


@functools.lru_cache(maxsize=None)
def _code_fingerprint() -> str:
    """Digest of the package's Python source and of Hydra's and OmegaConf's versions: what, besides
    ``conf/``, decides a run plan (the hashes, the models' input kinds)."""
    from importlib.metadata import version

    package = Path(__file__).resolve().parents[1]
    return _files_digest(package, sorted(package.rglob("*.py")),
                         salt=f"hydra-core {version('hydra-core')} omegaconf {version('omegaconf')}")


_RESULTS_OVERRIDE = "paths.results="
_RESULTS_PLACEHOLDER = "<results>"
_PATH_FIELDS = ("prepared", "prepared_sr", "run_dir", "eval_dir")


def _plan_cache_file(experiment: str, overrides: Sequence[str]) -> Path:
    """The cache file of a plan; a ``paths.results`` override stays out of the key (it enters
    only the path fields, which are stored relative to it: tests/spine/test_config.py checks)."""
    from meshae.paths import cache_dir

    kept = [o if not o.startswith(_RESULTS_OVERRIDE) else _RESULTS_OVERRIDE + _RESULTS_PLACEHOLDER for o in overrides]
    key = json.dumps([experiment, kept, conf_fingerprint(), _code_fingerprint()])
    return cache_dir() / "run_plans" / f"{experiment}-{hashlib.sha256(key.encode()).hexdigest()[:20]}.json"


def _results_override(overrides: Sequence[str]) -> str | None:
    values = [o[len(_RESULTS_OVERRIDE):] for o in overrides if o.startswith(_RESULTS_OVERRIDE)]
    return values[-1].rstrip("/") if values else None


def _move_paths(spec: dict, old: str, new: str) -> dict:
    """``spec`` with the path fields under ``old/`` moved under ``new/``."""
    moved = dict(spec)
    for name in _PATH_FIELDS:
        value = moved[name]
        if value is not None and value.startswith(old + "/"):
            moved[name] = new + value[len(old):]
    return moved


def _read_cached_plan(cache: Path, results: str | None) -> list[RunSpec] | None:
    """The stored plan with its paths under ``results``, or None when there is none or it is
    unreadable or of another RunSpec (then it is composed anew)."""
    try:
        specs = json.loads(cache.read_text())["runs"]
        if results is not None:
            specs = [_move_paths(spec, _RESULTS_PLACEHOLDER, results) for spec in specs]
        return [RunSpec(**spec) for spec in specs]
    except (OSError, ValueError, KeyError, TypeError):
        return None


def run_plan(experiment: str, overrides: Sequence[str] = ()) -> list[RunSpec]:
    """Every run the table of ``experiment`` needs (datasets x models x seeds).

    A ``model.seed_independent`` model (closed-form PCA) runs with the first seed only.

    ``overrides`` are applied to every run (and so enter the hashes). The experiment's
    ``table.name`` must equal its file name: the paths and the Snakemake targets rely on it.

    The plan is cached on disk under ``<cache>/run_plans``, keyed by the experiment, the overrides
    and the content of ``conf/`` and of the package source, because composing one costs ~0.3 s per
    (dataset, model) and the Snakefile plans every experiment on each invocation. A plan that does
    not compose is not cached: it fails fast, at its first composition.
    """
    from meshae.utils.atomic import atomic_write_text

    cache, results = _plan_cache_file(experiment, overrides), _results_override(overrides)
    cached = _read_cached_plan(cache, results)
    if cached is not None:
        return cached
    specs = _compose_run_plan(experiment, overrides)
    stored = [dataclasses.asdict(spec) for spec in specs]
    if results is not None:
        stored = [_move_paths(spec, results, _RESULTS_PLACEHOLDER) for spec in stored]
    atomic_write_text(cache, json.dumps({"runs": stored}, indent=1))
    return specs


def table_members(experiment: str, overrides: Sequence[str] = ()) -> tuple[frozenset[str], frozenset[str]]:
    """The datasets and models the table of ``experiment`` lists, without composing its runs
    when its plan is not cached (one composition instead of one per dataset and model): the
    Snakefile plans only the experiments that can hold a train job's run.

    Raises:
        ConfigError: as :func:`run_plan`.
    """
    from meshae.utils.atomic import atomic_write_text

    plan_file = _plan_cache_file(experiment, overrides)
    members_file = plan_file.with_suffix(".members.json")
    if plan_file.exists():
        specs = run_plan(experiment, overrides)
        return frozenset(s.dataset for s in specs), frozenset(s.model for s in specs)
    if not members_file.exists():
        table = compose_config([f"experiment={experiment}", *overrides]).table
        split = [d for listed in table.datasets for d in table.per_connectivity_datasets.get(listed, [])]
        atomic_write_text(members_file, json.dumps({"datasets": [*table.datasets, *split], "models": list(table.models)}))
    members = json.loads(members_file.read_text())
    return frozenset(members["datasets"]), frozenset(members["models"])


def _cclb_context(cfg: DictConfig) -> str | None:
    from meshae.run.cclb_jobs import context_hash

    return context_hash(cfg) if cfg.model.arch == "cclb_ae" else None


def _test_every(cfg: DictConfig) -> int:
    """``train.test_every`` with the model's own ``model.train`` on top (the train job's merge)."""
    from meshae.run.steps import effective_train

    return int(effective_train(to_plain(cfg, ["train", "model"]))["test_every"])


def _compose_run_plan(experiment: str, overrides: Sequence[str]) -> list[RunSpec]:
    base = compose_config([f"experiment={experiment}", *overrides])
    if base.table.name != experiment:
        raise ConfigError(f"experiment/{experiment}.yaml sets table.name={base.table.name!r}; it must be {experiment!r}")
    specs = []
    for listed in base.table.datasets:
        for model in base.table.models:
            for dataset in _job_datasets(base, listed, model, overrides):
                specs += _dataset_model_specs(experiment, base, dataset, model, overrides)
    return specs


def _job_datasets(base: DictConfig, dataset: str, model: str, overrides: Sequence[str]) -> list[str]:
    """The datasets whose jobs train ``model`` for the table's ``dataset``: its
    ``table.per_connectivity_datasets`` for a per-connectivity model, less ``table.not_run`` of
    the model, else the dataset itself.

    Raises:
        ConfigError: the split datasets do not hold exactly the dataset's sequences, or the dataset
            has test-only sequences or cross-dataset tests, which a split cannot keep.
    """
    from meshae.models.base import model_class

    split = list(base.table.per_connectivity_datasets.get(dataset, []))
    if not split:
        return [dataset]
    cfg = compose_config([f"dataset={dataset}", f"model={model}", *overrides])
    if not model_class(cfg.model.arch).per_connectivity:
        return [dataset]
    where = f"table.per_connectivity_datasets[{dataset}] of {base.table.name}"
    if list(cfg.dataset.test_only) or dataset in base.table.test_on:
        raise ConfigError(f"{where}: {dataset} has test-only sequences or cross-dataset tests; a split cannot keep them")
    # the sequences are known before loading only where the loader lists them (GALLOP's params.animals)
    parts = [compose_config([f"dataset={d}", *overrides]).dataset for d in split]
    if "animals" not in cfg.dataset.params or any(part.loader != cfg.dataset.loader for part in parts):
        raise ConfigError(f"{where}: a split needs datasets of {dataset}'s loader that list their sequences "
                          f"(params.animals), got loaders {[part.loader for part in parts]}")
    animals = [list(part.params.get("animals", [])) for part in parts]
    if sorted(sum(animals, [])) != sorted(cfg.dataset.params.animals):
        raise ConfigError(f"{where}: {split} hold {animals}, not the sequences of {dataset} "
                          f"({list(cfg.dataset.params.animals)})")
    skipped = list(base.table.not_run.get(model, []))
    unknown = [d for d in skipped if d not in split]
    if unknown:
        raise ConfigError(f"table.not_run[{model}] of {base.table.name} names {unknown}, not among {split}")
    return [d for d in split if d not in skipped]


def _dataset_model_specs(experiment: str, base: DictConfig, dataset: str, model: str,
                         overrides: Sequence[str]) -> list[RunSpec]:
    """The runs (one per seed, and their cross-dataset evaluations) of ``model`` on ``dataset``."""
    specs = []
    cfg = compose_config([f"experiment={experiment}", f"dataset={dataset}", f"model={model}", *overrides])
    plain_cfg = compose_config([f"dataset={dataset}", *overrides])
    if config_hash(cfg, "prepare") != config_hash(plain_cfg, "prepare"):
        raise ConfigError(
            f"experiment/{experiment}.yaml changes dataset.loader/params of {dataset!r}, but the prepared "
            f"data are shared by name (paths.prepared); add a dataset file (conf/dataset/<variant>.yaml) instead"
        )
    if cfg.dataset.name != dataset or cfg.model.name != model:
        raise ConfigError(
            f"dataset/{dataset}.yaml or model/{model}.yaml sets another name "
            f"({cfg.dataset.name!r}, {cfg.model.name!r}); names must equal the file names"
        )
    needs_sr = model_input_kind(cfg) == "semiregular"
    if needs_sr and cfg.dataset.semiregular is None:
        raise ConfigError(f"model {model!r} takes semi-regular meshes, but dataset {dataset!r} has no SR "
                          "collection (dataset.semiregular is null)")
    seeds = list(base.table.seeds)[:1] if cfg.model.seed_independent else list(base.table.seeds)
    context = _cclb_context(cfg)
    test_cfgs = [compose_config([f"dataset={test}", *overrides]) for test in base.table.test_on.get(dataset, [])]
    for seed in seeds:
        cfg.train.seed = int(seed)
        own = RunSpec(
            table=experiment, dataset=dataset, model=model, seed=int(seed), config_hash=config_hash(cfg),
            evaluate_hash=config_hash(cfg, "evaluate"), prepare_hash=config_hash(cfg, "prepare"),
            prepared=cfg.paths.prepared, prepared_sr=cfg.paths.prepared_sr if needs_sr else None,
            run_dir=run_dir_of(cfg), eval_dir=eval_dir_of(cfg),
            real_data=bool(cfg.dataset.real_data), cclb_context=context,
            test_every=_test_every(cfg),
        )
        specs.append(own)
        specs += [_cross_spec(own, cfg, test_cfg, needs_sr) for test_cfg in test_cfgs]
    return specs


def run_argument_parser(doc: str) -> argparse.ArgumentParser:
    """The command line of a diagnostic that loads one run of a plan: ``--table --model --seed
    --dataset --results``, the arguments of :func:`run_config` (the description: ``doc``'s first line)."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--table", required=True, help="the experiment whose plan holds the run")
    parser.add_argument("--model", required=True)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--dataset", default=None, help="the run's dataset, where the plan has several "
                                                        "(default: the plan's first)")
    parser.add_argument("--results", default="results")
    return parser


def run_config(experiment: str, model: str, seed: int = 0, results: str = "results",
               dataset: str | None = None) -> DictConfig:
    """The composed config of one run of ``experiment``'s plan (benchmarks and diagnostics that
    load a trained run: its directory is :func:`run_dir_of` of this config); ``dataset`` picks
    among the plan's datasets (None: its first run of ``model`` and ``seed``).

    Raises:
        ConfigError: the plan has no run of ``model`` with ``seed`` (on ``dataset``).
    """
    overrides = [f"paths.results={results}"]
    spec = next((s for s in run_plan(experiment, overrides) if s.model == model and s.seed == seed
                 and dataset in (None, s.dataset)), None)
    if spec is None:
        where = f" on {dataset}" if dataset else ""
        raise ConfigError(f"{experiment} has no run of model {model!r} with seed {seed}{where}")
    return compose_config([*spec.overrides, *overrides])
