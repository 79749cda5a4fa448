# Helper functions shared by the workflow files, and nothing else: run plans, hashes, data availability.

import functools
import sys
from pathlib import Path

from meshae.run.config import experiment_names

RESULTS = config["results"].rstrip("/")
# the experiments of the conf/ that composes them (MESHAE_CONF_DIR, meshae.run.config.config_dir)
EXPERIMENTS = experiment_names()
# The generic `table` job builds every table except the external ones.
RECONSTRUCTION_TABLE = r"(?!(?:{})\b)[A-Za-z0-9_]+".format("|".join(config["external_tables"]) or "\\b\\B")


@functools.lru_cache(maxsize=None)
def run_plan(table):
    """The runs of conf/experiment/<table>.yaml with their paths (meshae.run.config.run_plan)."""
    from meshae.run.config import run_plan as plan

    return tuple(plan(table, [*config["overrides"], f"paths.results={RESULTS}"]))


SKIPPED_TABLES = {}  # table -> why config["overrides"] do not compose with it (run_index)


def _plan_or_skip(table):
    """run_plan(table), or None (noted in SKIPPED_TABLES) where config["overrides"] do not compose with it."""
    from meshae.run.config import ConfigError

    try:
        return run_plan(table)
    except ConfigError as error:  # config["overrides"] may fit some experiments only (a SYN parameter)
        lines = str(error).splitlines()  # "invalid configuration (overrides ...):", then the reason
        SKIPPED_TABLES[table] = lines[1] if len(lines) > 1 else lines[0]
        return None


@functools.lru_cache(maxsize=None)
def _members(table):
    """(datasets, models) the table lists, or None where config["overrides"] do not compose with it."""
    from meshae.run.config import ConfigError, table_members

    try:
        return table_members(table, [*config["overrides"], f"paths.results={RESULTS}"])
    except ConfigError:
        _plan_or_skip(table)  # notes why in SKIPPED_TABLES
        return None


def _lists(table, dataset, model):
    """Whether the table of ``table`` lists ``dataset`` and ``model``."""
    members = _members(table)
    return members is not None and dataset in members[0] and model in members[1]


@functools.lru_cache(maxsize=None)
def run_index(dataset, model):
    """{run key: RunSpec} of (dataset, model) over every experiment: a training run is named by its
    config hash, not by a table, so tables with the same run share it. The table it is composed
    from (a param of its train job, and its MLflow experiment) is the one a finished run was
    trained under while that table still plans it, else the first that plans it with the densest
    test curve (meshae.run.snakemake_job.train_table, densest_curve_table): adding a table that
    shares a finished run leaves it alone.
    Only the experiments whose table lists the dataset and the model are planned."""
    from meshae.run.snakemake_job import densest_curve_table, train_table

    planned = {}
    # external tables too (Table 9.5's study trains through the train rule), but after the
    # reconstruction tables: a new run both plan is named by the reconstruction table
    for table in sorted(EXPERIMENTS, key=lambda name: name in config["external_tables"]):
        if _lists(table, dataset, model):
            for spec in _plan_or_skip(table) or ():
                if (spec.dataset, spec.model) == (dataset, model):
                    planned.setdefault(spec.run_key, {}).setdefault(spec.table, spec)
    index = {}
    for key, by_table in planned.items():
        run_json = Path(RESULTS, "train", dataset, model, key, "run.json")
        planned_table = densest_curve_table({table: spec.test_every for table, spec in by_table.items()})
        index[key] = by_table[train_table(planned_table, list(by_table), run_json)]
    return index


def train_spec(wildcards):
    """The RunSpec of a train job's wildcards (dataset, model, run = seed<k>-<hash>)."""
    spec = run_index(wildcards.dataset, wildcards.model).get(wildcards.run)
    if spec is None:
        skipped = "".join(f"\n  {table}: {why}" for table, why in sorted(SKIPPED_TABLES.items()))
        raise ValueError(f"train/{wildcards.dataset}/{wildcards.model}/{wildcards.run} is no run of any experiment"
                         + (f"; config overrides {config['overrides']} left out these tables:{skipped}" if skipped else ""))
    return spec


def run_spec(wildcards):
    """The RunSpec of an evaluate job's wildcards (an evaluate_on job's name the test dataset too)."""
    test = wildcards.get("test") if hasattr(wildcards, "get") else None
    for spec in run_plan(wildcards.table):
        if (spec.dataset, spec.model, str(spec.seed), spec.test_dataset) == (wildcards.dataset, wildcards.model,
                                                                             wildcards.seed, test):
            return spec
    raise ValueError(f"{wildcards.dataset}/{wildcards.model}/seed{wildcards.seed} is not a run of table {wildcards.table}")


@functools.lru_cache(maxsize=None)
def prepare_hash(dataset):
    """Config hash of the prepare stage of a dataset."""
    from meshae.run.config import compose_config, config_hash

    return config_hash(compose_config([f"dataset={dataset}", *config["overrides"]]), "prepare")


@functools.lru_cache(maxsize=None)
def table_hash(table):
    """Config hash of a table's own settings (title, columns, scale, ...)."""
    from meshae.run.config import compose_config, config_hash

    return config_hash(compose_config([f"experiment={table}", *config["overrides"]]), "table")


@functools.lru_cache(maxsize=None)
def data_available(dataset):
    """False when a real-data dataset's files are absent (generated datasets are always there)."""
    from meshae.run.config import dataset_available

    return dataset_available(dataset, config["overrides"])


def available_tables(tables):
    """The tables whose datasets are all available; say which are skipped and why."""
    keep = []
    for table in tables:
        used = {spec.dataset for spec in run_plan(table)} | {spec.test_dataset for spec in run_plan(table) if spec.test_dataset}
        missing = sorted(dataset for dataset in used if not data_available(dataset))
        if missing:
            print(f"meshae: skipping table {table}: no data for {', '.join(missing)}", file=sys.stderr)
        else:
            keep.append(table)
    return keep


def external_tables():
    """Tables built by another rule file (config["external_tables"]) whose rule file is present."""
    rules_dir = Path(workflow.basedir, "rules")
    return [name for name, rule_file in config["external_tables"].items() if (rules_dir / rule_file).exists()]


def _data_inputs(spec):
    inputs = {"prepared": f"{spec.prepared}/index.json"}
    if spec.prepared_sr is not None:
        inputs["prepared_sr"] = f"{spec.prepared_sr}/index.json"
    return inputs


def train_inputs(wildcards):
    """A train job's data: the prepared collection, the SR collection for SR models, and the
    collection context (rules/cclb.smk) for a CCLB-AE."""
    from meshae.run.cclb_jobs import context_outputs

    spec = train_spec(wildcards)
    return {**_data_inputs(spec), **context_outputs(spec, RESULTS)}


def cclb_overrides(wildcards):
    """The overrides of a planned run whose CCLB context a cclb_* job builds."""
    from meshae.run.cclb_jobs import find_context_overrides

    specs = list(run_index(wildcards.dataset, wildcards.model).values())
    return [*find_context_overrides(wildcards.dataset, wildcards.model, wildcards.context, specs)]


def evaluate_inputs(wildcards):
    """An evaluate job's data and its training run (model bundle, run.json)."""
    spec = run_spec(wildcards)
    return {**_data_inputs(spec), "model": f"{spec.run_dir}/model.pt", "run": f"{spec.run_dir}/run.json"}


def sr_inputs(wildcards):
    """prepare_sr's inputs: the prepared collection and one Table 7.1 remeshing per sequence (by name)."""
    from meshae.run.remesh_jobs import sr_remeshings

    remeshings = sr_remeshings(wildcards.dataset, config["overrides"])
    inputs = {"prepared": f"{RESULTS}/prepare/{wildcards.dataset}/index.json"}
    inputs.update({name: f"{RESULTS}/remesh/{dataset}/{shape}.npz" for name, (dataset, shape) in remeshings.items()})
    return inputs


# Remeshing study (rules/remesh.smk): the plan lives in meshae.run.remesh_jobs.


def remesh_shapes():
    """(dataset, shape, conf/remesh name) of the shapes of Table 7.1 whose data are present."""
    from meshae.run.remesh_jobs import remesh_shapes as shapes

    return shapes(config["overrides"], gallop_available=data_available("gallop"))


def remesh_hash(wildcards):
    """Config/code/data hash of one remesh job (its params: a change re-runs just that job)."""
    from meshae.run.remesh_jobs import remesh_hash as job_hash

    return job_hash(wildcards.dataset, wildcards.shape, config["overrides"])


def remesh_frame_stride(wildcards):
    from meshae.run.remesh_jobs import remesh_table

    return remesh_table(config["overrides"])["frame_stride"]


def remesh_table_notes(wildcards):
    """Table 7.1's notes (params of its table job, so that editing them rebuilds the table)."""
    from meshae.run.remesh_jobs import remesh_table

    return remesh_table(config["overrides"])["notes"]


# Time-series study (rules/timeseries.smk).

def external_table_pattern(rule_file):
    """Wildcard pattern of the config["external_tables"] built by ``rule_file`` (none: matches nothing)."""
    return "|".join(name for name, owner in config["external_tables"].items() if owner == rule_file) or "\\b\\B"


TIMESERIES_TABLE = external_table_pattern("timeseries.smk")


def timeseries_run(wildcards):
    """The RunSpec of a time-series job (by its run key, or by table and seed)."""
    for spec in run_plan(wildcards.table):
        if (spec.dataset, spec.model) == (wildcards.dataset, wildcards.model) and spec.test_dataset is None:
            if str(spec.seed) == wildcards.get("seed", str(spec.seed)):
                return spec
    raise ValueError(f"{wildcards.dataset}/{wildcards.model} is not a run of table {wildcards.table}")


def timeseries_hash(wildcards):
    from meshae.run.config import compose_config
    from meshae.run.timeseries_jobs import timeseries_hash as digest

    spec = timeseries_run(wildcards)
    return digest(compose_config([*spec.overrides, f"paths.results={RESULTS}", *config["overrides"]]))


def timeseries_predictions(table):
    return [
        f"{RESULTS}/timeseries/{table}/{spec.dataset}/{spec.model}/seed{spec.seed}/chosen.json"
        for spec in run_plan(table)
        if spec.test_dataset is None
    ]


# Snakemake report (rules/report.smk).

# <dataset>[_on_<test dataset>]-<model>-seed<k>-<figure>.png in results/report/figures/<table>/
REPORT_FIGURE_PATTERN = "{dataset,[A-Za-z0-9_]+}-{model,[A-Za-z0-9_]+}-seed{seed,[0-9]+}-{figure}.png"


def report_figure_inputs(wildcards):
    """A table's md (its job joins the report's DAG) and its runs' run.json and summary.json."""
    specs = run_plan(wildcards.table)
    return {
        "table": f"{RESULTS}/tables/{wildcards.table}.md",
        "runs": sorted({f"{spec.run_dir}/run.json" for spec in specs}),
        "summaries": [f"{spec.eval_dir}/summary.json" for spec in specs],
    }


def collect_report_figures(table, out_dir, log_path):
    """Copy the loss curves and error maps of a table's runs into out_dir (REPORT_FIGURE_PATTERN)."""
    import shutil

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    copied, missing, seen_runs = 0, [], set()
    for spec in run_plan(table):
        dataset = spec.dataset + (f"_on_{spec.test_dataset}" if spec.test_dataset else "")
        sources = sorted(Path(spec.eval_dir, "figures").glob("error_map_*.png"))
        if not sources:
            missing.append(f"{spec.eval_dir}/figures/error_map_*.png")
        if spec.run_dir not in seen_runs:
            seen_runs.add(spec.run_dir)
            sources.insert(0, Path(spec.run_dir, "figures", "loss_curve.png"))
        for source in sources:
            if source.exists():
                shutil.copy2(source, out / f"{dataset}-{spec.model}-seed{spec.seed}-{source.stem}.png")
                copied += 1
            else:
                missing.append(str(source))
    with open(log_path, "w") as handle:
        print(f"report_figures {table}: copied {copied} figures to {out}", file=handle)
        for path in missing:
            print(f"  missing: {path} (a job run before it drew figures; `snakemake -c2 -f <its output>` redraws)",
                  file=handle)


# Remeshing a user's folder (rules/remesh_folder.smk).


def remesh_folder_input(wildcards):
    """The folder (or file) of `--config remesh_folder=PATH`; a clear error when it is not set."""
    from snakemake.exceptions import WorkflowError

    folder = config.get("remesh_folder")
    if not folder:
        raise WorkflowError("remesh_folder: say which meshes, e.g. snakemake -c2 remesh_folder --config remesh_folder=PATH")
    if not Path(folder).exists():
        raise WorkflowError(f"remesh_folder: {folder} does not exist")
    return folder


def convergence_inputs(wildcards):
    """{model: [run.json of each seed]} of the table's runs."""
    runs = {}
    for spec in run_plan(wildcards.table):
        runs.setdefault(spec.model, []).append(f"{spec.run_dir}/run.json")
    return runs


CONVERGENCE_TABLE = external_table_pattern("convergence.smk")
