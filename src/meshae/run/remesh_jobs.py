"""The remeshing study's workflow jobs (``workflow/rules/remesh.smk``): Table 7.1's plan and
the bodies of its thin scripts.

The plan comes from ``conf/experiment/table_7_1.yaml`` (which shapes, which ``conf/remesh``
pipeline config each uses, the template frame) composed with the workflow's overrides. The job
bodies read the data and write the npz / JSON / picture files; they call :mod:`meshae.remesh`
and :mod:`meshae.studies.remeshing`, which know no file layout. Everything here is a plain
Python call, so the DAG's remeshing stages can be run and tested without Snakemake.
"""

from __future__ import annotations

import functools
import json
import sys
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from meshae.run.snakemake_job import job_scope

__all__ = [
    "remesh_table", "remesh_config", "dataset_params", "remesh_shapes", "remesh_config_name",
    "remesh_hash", "template_kind", "remesh_now", "sr_remeshings", "run_remesh_job",
    "remesh_shape_job", "shape_errors_job", "table_7_1_job",
]

STAGES = ("remesh", "errors", "table")


def _container(overrides: Sequence[str], *extra: str) -> Any:
    """Compose with Table 7.1's experiment always present, so that one list of overrides
    (``config["overrides"]``, e.g. ``remesh.table.frame_stride=4``) is valid for every part."""
    from meshae.run.config import compose_config

    return compose_config(["experiment=table_7_1", *extra, *overrides])


@functools.lru_cache(maxsize=None)
def _remesh_table(overrides: tuple[str, ...]) -> dict:
    from omegaconf import OmegaConf

    cfg = _container(overrides)
    return OmegaConf.to_container(cfg.remesh.table, resolve=True)


def remesh_table(overrides: Sequence[str] = ()) -> dict:
    """The ``remesh.table`` block of ``conf/experiment/table_7_1.yaml`` after overrides."""
    return _remesh_table(tuple(overrides))


@functools.lru_cache(maxsize=None)
def _remesh_config(name: str, overrides: tuple[str, ...]) -> str:
    from omegaconf import OmegaConf

    cfg = _container(overrides, f"+remesh={name}")
    pipeline = OmegaConf.to_container(cfg.remesh, resolve=True)
    pipeline.pop("table", None)  # the study's plan, not a pipeline setting
    return json.dumps(pipeline)


def remesh_config(name: str, overrides: Sequence[str] = ()) -> dict:
    """The resolved pipeline config ``conf/remesh/<name>.yaml`` (a fresh dict per call)."""
    return json.loads(_remesh_config(name, tuple(overrides)))


@functools.lru_cache(maxsize=None)
def _dataset_params(dataset: str, overrides: tuple[str, ...]) -> str:
    from omegaconf import OmegaConf

    cfg = _container(overrides, f"dataset={dataset}")
    return json.dumps(OmegaConf.to_container(cfg.dataset.params, resolve=True))


def dataset_params(dataset: str, overrides: Sequence[str] = ()) -> dict:
    """The registry parameters of ``conf/dataset/<dataset>.yaml``."""
    return json.loads(_dataset_params(dataset, tuple(overrides)))


def remesh_shapes(overrides: Sequence[str] = (), gallop_available: bool = True) -> list[tuple[str, str, str]]:
    """``(dataset, shape, conf/remesh name)`` of every shape of Table 7.1 whose data are present."""
    table = remesh_table(overrides)
    shapes: list[tuple[str, str, str]] = []
    if gallop_available:
        shapes += [("gallop", animal, name) for animal, name in table["gallop"].items()]
    else:
        print("meshae: Table 7.1 without GALLOP: its real meshes are absent", file=sys.stderr)
    if table.get("beams"):
        from meshae.datasets.beams import COMPONENTS

        components = table["beams"].get("components") or [c.name for c in COMPONENTS]
        shapes += [("beams", component, table["beams"]["config"]) for component in components]
    return shapes


def remesh_config_name(dataset: str, shape: str, overrides: Sequence[str] = ()) -> str:
    """Which ``conf/remesh`` config remeshes ``dataset/shape`` in Table 7.1."""
    table = remesh_table(overrides)
    if dataset == "gallop" and shape in table["gallop"]:
        return table["gallop"][shape]
    if dataset == "beams" and table.get("beams"):
        return table["beams"]["config"]
    raise ValueError(f"{dataset}/{shape} is not a shape of Table 7.1")


def template_kind(dataset: str, overrides: Sequence[str] = ()) -> str:
    """``"reference"`` (GALLOP's reference pose, when configured) or ``"frame"``."""
    table = remesh_table(overrides)
    return "reference" if dataset == "gallop" and table.get("gallop_template") == "reference" else "frame"


def remesh_hash(dataset: str, shape: str, overrides: Sequence[str] = ()) -> str:
    """Hash of everything a remesh job's result depends on (config, code, data, template):
    the rule's ``params``, so that Snakemake re-runs exactly the jobs it changes."""
    from meshae.remesh.pipeline import RemeshConfig, code_version
    from meshae.utils.cache import content_hash

    resolved = RemeshConfig.from_mapping(remesh_config(remesh_config_name(dataset, shape, overrides), overrides))
    table = remesh_table(overrides)
    return content_hash(params={
        "config": resolved.identity(), "code": code_version(), "data": dataset_params(dataset, overrides),
        "template": (["reference", table["template_frame"]] if template_kind(dataset, overrides) == "reference"
                     else table["template_frame"]),
    })[:12]


def remesh_now(dataset: str, shape: str, out_path, overrides: Sequence[str] = ()) -> None:
    """The remesh job of ``dataset/shape`` as a plain call (no Snakemake): writes ``out_path``."""
    from meshae.paths import shared_data_dir

    table = remesh_table(overrides)
    remesh_shape_job(dataset, shape, remesh_config(remesh_config_name(dataset, shape, overrides), overrides),
                     out_path, gallop_root=shared_data_dir() / "gallop",
                     dataset_params=dataset_params(dataset, overrides), template_frame=table["template_frame"],
                     template=template_kind(dataset, overrides))


def sr_remeshings(dataset: str, overrides: Sequence[str] = ()) -> dict[str, tuple[str, str]]:
    """``{sequence: (remesh dataset, shape)}`` whose remesh jobs the SR collection of
    ``conf/dataset/<dataset>.yaml`` needs (``dataset.semiregular: remesh``), from its config
    alone: GALLOP's animals, BEAMS' components. Empty for native or no SR collection."""
    from omegaconf import OmegaConf

    from meshae.run.config import ConfigError, compose_config

    cfg = compose_config([f"dataset={dataset}", *overrides])
    if cfg.dataset.semiregular != "remesh":
        return {}
    params = OmegaConf.to_container(cfg.dataset.params, resolve=True)
    if cfg.dataset.loader == "gallop":
        names = list(params.get("animals") or ["horse", "camel", "elephant"])
    elif cfg.dataset.loader == "beams":
        from meshae.datasets.beams import COMPONENTS

        names = list(params.get("components") or [c.name for c in COMPONENTS])
    else:
        raise ConfigError(f"dataset {dataset!r}: semiregular=remesh is planned for the gallop and beams loaders "
                          f"(Table 7.1's remesh jobs), not {cfg.dataset.loader!r}")
    return {name: (cfg.dataset.loader, name) for name in names}


def run_remesh_job(smk: Any, stage: str) -> None:
    """Body of ``workflow/scripts/remesh_<stage>.py`` for the Snakemake job object ``smk``."""
    from meshae.paths import shared_data_dir

    if stage not in STAGES:
        raise ValueError(f"stage must be one of {STAGES}, got {stage!r}")
    overrides = list(smk.config.get("overrides", []))
    table = remesh_table(overrides)
    gallop_root = shared_data_dir() / "gallop"
    with job_scope(smk):
        if stage == "table":
            beams = [shape for dataset, shape, _ in remesh_shapes(overrides, gallop_available=True) if dataset == "beams"]
            table_7_1_job(list(smk.input), Path(smk.output.md).parent,
                          groups={"beams": beams} if beams else None, notes=table["notes"])
            return
        dataset, shape = smk.wildcards.dataset, smk.wildcards.shape
        common = dict(dataset_params=dataset_params(dataset, overrides), template_frame=table["template_frame"],
                      template=template_kind(dataset, overrides))
        if stage == "remesh":
            remesh_shape_job(dataset, shape, remesh_config(remesh_config_name(dataset, shape, overrides), overrides),
                             smk.output[0], gallop_root=gallop_root, **common)
        else:
            shape_errors_job(dataset, shape, smk.input[0], smk.output[0], authors_root=gallop_root,
                             frame_stride=table["frame_stride"], **common)


# --------------------------------------------------------------------------- job bodies


def _template_vertices(sequence, dataset: str, shape: str, template: str, template_frame: int, gallop_root):
    from meshae.datasets.gallop import load_gallop_reference_pose

    if template == "frame":
        return np.asarray(sequence.vertices[template_frame], dtype=np.float64)
    if template == "reference" and dataset == "gallop":
        return load_gallop_reference_pose(gallop_root, shape, sequence.faces)
    raise ValueError(f"template must be 'frame' (any dataset) or 'reference' (GALLOP), got {template!r} for {dataset}")


def remesh_shape_job(
    dataset: str, shape: str, remesh_config: Mapping, out_path, *, dataset_params: Mapping | None = None,
    template_frame: int = 0, template: str = "frame", gallop_root=None,
) -> None:
    """Remesh the template of one shape (frame ``template_frame``, or GALLOP's reference pose
    with ``template="reference"``; cached by content) and save the result npz."""
    from meshae.datasets.registry import load_sequence
    from meshae.remesh.pipeline import remesh_mesh, save_remeshing

    sequence = load_sequence(dataset, shape, **dict(dataset_params or {}))
    vertices = _template_vertices(sequence, dataset, shape, template, template_frame, gallop_root)
    result = remesh_mesh(vertices, sequence.faces, remesh_config, source=f"{dataset}/{shape}")
    save_remeshing(result, out_path)


def _remeshing_picture(result, dataset: str, shape: str, path: Path) -> None:
    """``<errors json>.png``: input | base mesh | SR mesh coloured by its distance to the input
    (:func:`meshae.viz.figures.remeshing_figure`). A figure is a view of a finished result: a
    failure to draw is logged, not raised."""
    import logging

    try:
        from meshae.viz.figures import remeshing_figure, save_figure
        from meshae.viz.render import camera_for

        figure = remeshing_figure(result.ir_vertices, result.ir_faces, result.sr.base_vertices, result.sr.base_faces,
                                  result.sr.vertices, result.sr.faces, camera=camera_for(dataset),
                                  title=f"{dataset}/{shape}: semi-regular remeshing, level {result.sr.level}")
        save_figure(figure, path)
    except Exception:  # noqa: BLE001 - see the docstring
        logging.getLogger("meshae.remesh").exception("could not draw %s", path)


def shape_errors_job(
    dataset: str, shape: str, remeshing_path, out_json, *, dataset_params: Mapping | None = None,
    authors_root=None, template_frame: int = 0, template: str = "frame", frame_stride: int = 1,
) -> None:
    """Per-frame errors of our remeshing (and of the authors' SR frames, GALLOP) as JSON
    (:func:`meshae.studies.remeshing.shape_errors`), and the remeshing's picture beside it."""
    from meshae.datasets.registry import load_sequence
    from meshae.remesh.pipeline import load_remeshing
    from meshae.studies.remeshing import normalized_frames, shape_errors
    from meshae.utils.atomic import atomic_write_text

    sequence = load_sequence(dataset, shape, **dict(dataset_params or {}))
    frames = normalized_frames(sequence)
    result = load_remeshing(remeshing_path)
    _remeshing_picture(result, dataset, shape, Path(out_json).with_suffix(".png"))
    authors = None
    if authors_root is not None and dataset == "gallop":
        from meshae.datasets.gallop import load_gallop_authors_reference_template, load_gallop_semiregular

        theirs = load_gallop_semiregular(authors_root, [shape])[0]
        explicit = None
        if template == "reference":  # their SR of the reference pose ("..._proj2ref_igl.obj")
            explicit = load_gallop_authors_reference_template(authors_root, theirs, sequence.faces)
        authors = (theirs.vertices, theirs.faces, explicit)
    payload = shape_errors(frames, sequence.faces, result, shape=shape,
                           frames_index=np.arange(0, len(frames), max(1, int(frame_stride))), authors=authors,
                           template_frame=template_frame, derived_frames=bool((sequence.info or {}).get("derived", False)))
    atomic_write_text(out_json, json.dumps(payload, indent=1))


def table_7_1_job(error_jsons: Sequence, out_dir, groups: Mapping[str, Sequence[str]] | None = None,
                  notes: Sequence[str] = ()) -> None:
    """Assemble Table 7.1 from the per-shape JSON files and write ``table_7_1.{csv,md}``."""
    from meshae.studies.remeshing import table_7_1, write_table_7_1

    summaries, derived = [], []
    for path in error_jsons:
        payload = json.loads(Path(path).read_text())
        if payload.get("derived_frames"):
            derived.append(payload["ours"]["shape"])
        summaries += [payload[m] for m in ("ours", "authors") if m in payload]
    extra = [f"{', '.join(derived)}: irregular frames are DERIVED from the authors' SR frames (SOURCES.md 1d), "
             "so the authors' SR error there is ~0 by construction."] if derived else []
    write_table_7_1(table_7_1(summaries, groups), out_dir, notes=list(notes) + extra)
