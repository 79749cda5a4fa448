# Semi-regular remeshing (chapter 6, §7.2) and Table 7.1 (§7.2.3).
#
#   remesh          results/remesh/<dataset>/<shape>.npz     pipeline result of the template frame
#                   (meshae.studies.remeshing.remesh_shape_job; also cached by content under data/cache)
#   remesh_errors   results/remesh/errors/<dataset>/<shape>.json   per-frame errors, ours + authors' SR
#   table_7_1_md    results/tables/table_7_1.{md,csv}          (target: `snakemake -c2 table_7_1`)
#
# Settings: conf/experiment/table_7_1.yaml (shapes, which conf/remesh/<config> each uses) and
# conf/remesh/*.yaml (pipeline). config["overrides"] apply to the compositions too.

import contextlib
import functools
import json


@functools.lru_cache(maxsize=None)
def _remesh_table():
    from omegaconf import OmegaConf
    from meshae.run.config import compose_config

    cfg = compose_config(["experiment=table_7_1", *config["overrides"]])
    return OmegaConf.to_container(cfg.remesh.table, resolve=True)


@functools.lru_cache(maxsize=None)
def _remesh_config(name):
    from omegaconf import OmegaConf
    from meshae.run.config import compose_config

    cfg = compose_config([f"+remesh={name}", *config["overrides"]])
    return json.dumps(OmegaConf.to_container(cfg.remesh, resolve=True))


@functools.lru_cache(maxsize=None)
def _dataset_params(dataset):
    from omegaconf import OmegaConf
    from meshae.run.config import compose_config

    cfg = compose_config([f"dataset={dataset}", *config["overrides"]])
    return json.dumps(OmegaConf.to_container(cfg.dataset.params, resolve=True))


@functools.lru_cache(maxsize=None)
def _remesh_shapes():
    """(dataset, shape, conf/remesh name) of every shape of Table 7.1 whose data are present."""
    table = _remesh_table()
    shapes = []
    if data_available("gallop"):
        shapes += [("gallop", animal, name) for animal, name in table["gallop"].items()]
    else:
        print("meshae: Table 7.1 without GALLOP: its real meshes are absent", file=sys.stderr)
    if table.get("beams"):
        from meshae.datasets.beams import COMPONENTS

        components = table["beams"].get("components") or [c.name for c in COMPONENTS]
        shapes += [("beams", component, table["beams"]["config"]) for component in components]
    return tuple(shapes)


def _remesh_config_name(wildcards):
    for dataset, shape, name in _remesh_shapes():
        if (dataset, shape) == (wildcards.dataset, wildcards.shape):
            return name
    raise ValueError(f"{wildcards.dataset}/{wildcards.shape} is not a shape of Table 7.1")


def _remesh_hash(wildcards):
    from meshae.remesh.pipeline import RemeshConfig, code_version
    from meshae.utils.cache import content_hash

    resolved = RemeshConfig.from_mapping(json.loads(_remesh_config(_remesh_config_name(wildcards))))
    return content_hash(params={"config": resolved.identity(), "code": code_version(),
                                "data": json.loads(_dataset_params(wildcards.dataset)),
                                "template": _remesh_template(wildcards.dataset)})[:12]


def _remesh_template(dataset):
    """What is remeshed: ("frame", index), or ("reference", index) for GALLOP's reference pose."""
    table = _remesh_table()
    kind = table.get("gallop_template", "frame") if dataset == "gallop" else "frame"
    return [kind, table["template_frame"]] if kind == "reference" else table["template_frame"]


def _remesh_template_kind(dataset):
    return "reference" if dataset == "gallop" and _remesh_table().get("gallop_template") == "reference" else "frame"


@contextlib.contextmanager
def _remesh_log(path):
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a", buffering=1) as handle, contextlib.redirect_stdout(handle), contextlib.redirect_stderr(handle):
        yield


rule remesh:
    output:
        f"{RESULTS}/remesh/{{dataset}}/{{shape}}.npz",
    wildcard_constraints:
        shape="[A-Za-z0-9_]+",
    params:
        config_hash=_remesh_hash,
    log:
        f"{RESULTS}/logs/remesh/{{dataset}}/{{shape}}.log",
    threads: 1
    resources:
        mem_mb=8000,
        runtime=60,
    conda:
        "../../environment.yml"
    run:
        from meshae.paths import shared_data_dir
        from meshae.studies.remeshing import remesh_shape_job

        with _remesh_log(log[0]):
            remesh_shape_job(wildcards.dataset, wildcards.shape, json.loads(_remesh_config(_remesh_config_name(wildcards))),
                             output[0], dataset_params=json.loads(_dataset_params(wildcards.dataset)),
                             template_frame=_remesh_table()["template_frame"],
                             template=_remesh_template_kind(wildcards.dataset), gallop_root=shared_data_dir() / "gallop")


rule remesh_errors:
    input:
        f"{RESULTS}/remesh/{{dataset}}/{{shape}}.npz",
    output:
        f"{RESULTS}/remesh/errors/{{dataset}}/{{shape}}.json",
    wildcard_constraints:
        shape="[A-Za-z0-9_]+",
    params:
        frame_stride=lambda wildcards: _remesh_table()["frame_stride"],
    log:
        f"{RESULTS}/logs/remesh/errors/{{dataset}}/{{shape}}.log",
    threads: 1
    resources:
        mem_mb=8000,
        runtime=30,
    conda:
        "../../environment.yml"
    run:
        from meshae.paths import shared_data_dir
        from meshae.studies.remeshing import shape_errors_job

        with _remesh_log(log[0]):
            shape_errors_job(wildcards.dataset, wildcards.shape, input[0], output[0],
                             dataset_params=json.loads(_dataset_params(wildcards.dataset)),
                             authors_root=shared_data_dir() / "gallop", template_frame=_remesh_table()["template_frame"],
                             template=_remesh_template_kind(wildcards.dataset), frame_stride=params.frame_stride)


# The generic reconstruction `table` rule must never claim Table 7.1 (it has no run plan).
ruleorder: table_7_1_md > table


rule table_7_1_md:
    input:
        lambda wildcards: [f"{RESULTS}/remesh/errors/{dataset}/{shape}.json" for dataset, shape, _ in _remesh_shapes()],
    output:
        md=f"{RESULTS}/tables/table_7_1.md",
        csv=f"{RESULTS}/tables/table_7_1.csv",
    params:
        notes=lambda wildcards: _remesh_table()["notes"],
    log:
        f"{RESULTS}/logs/tables/table_7_1.log",
    threads: 1
    conda:
        "../../environment.yml"
    run:
        from meshae.studies.remeshing import table_7_1_job

        beams = [shape for dataset, shape, _ in _remesh_shapes() if dataset == "beams"]
        with _remesh_log(log[0]):
            table_7_1_job(list(input), Path(output.md).parent, groups={"beams": beams} if beams else None,
                          notes=params.notes)
