"""Run layer of the CCLB-AE's collection context (§5.3.2), for ``workflow/rules/cclb.smk``.

Three cached stages before training, so that a new seed or another model on the same collection
reuses them (each writes a JSON report; the arrays live in the content-keyed disk cache
:func:`meshae.paths.cache_dir`, where the model finds them again):

* :func:`operators_step` — DiffusionNet operators (mass, eigenbasis, gradients) of every frame
  of the collection (``operators: frame``) or of every template (``template``).
* :func:`maps_step` — unsupervised p2p maps between the templates of the training
  connectivities (both directions), their cycle consistency, and with ``maps: unsupervised`` the
  maps of every frame to its template with their geodesic error against the true identity.
* :func:`basis_step` — the functional-map network and its CCLB (Algorithm 1); eigenvalues
  ``Λ_0`` and the consistency residual.

Paths: ``<results>/cclb/<dataset>/<model>/<context hash>/{operators,maps,basis}.json`` where the
hash covers only what the context depends on (dataset, the model's ``k1, k2, k_eig, operators,
maps, map_params``), not the seed or the optimizer.
"""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig

from meshae.run.config import check_config, config_hash, to_plain
from meshae.utils.atomic import atomic_write_text
from meshae.utils.cache import content_hash

__all__ = ["CONTEXT_KEYS", "context_hash", "context_dir", "operators_step", "maps_step", "basis_step", "run_cclb_job",
           "context_outputs", "find_context_overrides"]

log = logging.getLogger("meshae.cclb")

CONTEXT_KEYS = ("k1", "k2", "k_eig", "operators", "maps", "map_params", "frame_map_params")
STAGES = ("operators", "maps", "basis")


def context_hash(cfg: DictConfig) -> str:
    """Digest of what the collection context depends on (dataset and the model's context keys)."""
    model = to_plain(cfg, ["model"])["model"]
    params = {"prepare": config_hash(cfg, "prepare"), "test_only": list(cfg.dataset.test_only),
              "normalization": to_plain(cfg, ["dataset"])["dataset"]["normalization"],
              "model": {key: model.get(key) for key in CONTEXT_KEYS}}
    return content_hash(params=params)[:12]


def context_dir(cfg: DictConfig) -> Path:
    return context_dir_of(cfg.paths.results, cfg.dataset.name, cfg.model.name, context_hash(cfg))


def context_dir_of(results: str, dataset: str, model: str, context: str) -> Path:
    """``<results>/cclb/<dataset>/<model>/<context>``: the three stages' outputs."""
    return Path(results) / "cclb" / dataset / model / context


def _write(path: Path, payload: dict[str, Any]) -> Path:
    return atomic_write_text(path, json.dumps(payload, indent=1, sort_keys=True, default=float) + "\n")


def _model_and_members(cfg: DictConfig):
    """The (untrained) CCLB-AE of ``cfg.model`` with every connectivity of the collection added."""
    from meshae.models import build_model
    from meshae.models.cclb_ae import CCLBAutoencoder
    from meshae.run.steps import load_members, model_kwargs

    check_config(cfg)
    model = build_model(cfg.model.arch, None, cfg.model.latent_dim, **model_kwargs(cfg))
    if not isinstance(model, CCLBAutoencoder):
        raise ValueError(f"the CCLB stages need a CCLB-AE model, got model={cfg.model.name} ({type(model).__name__})")
    members = load_members(cfg)
    for member in members:
        model.add_connectivity(member.connectivity(model.input_kind))
    return model, members


def operators_step(cfg: DictConfig) -> Path:
    """Operators of every frame (all splits) or template, warmed in the disk cache; a report."""
    import torch

    model, members = _model_and_members(cfg)
    report: dict[str, Any] = {"operators": model.operator_mode, "k_eig": model.k_eig, "sequences": {}}
    for member in members:
        began = time.perf_counter()
        frames = member.inputs(model.input_kind) if model.operator_mode == "frame" else member.inputs(model.input_kind, first=1)
        count = model.warm_operators(torch.as_tensor(frames), member.name)
        report["sequences"][member.name] = {"frames": count, "vertices": int(frames.shape[1]),
                                            "seconds": time.perf_counter() - began}
        log.info("operators of %s: %d frames in %.1f s", member.name, count, time.perf_counter() - began)
    return _write(context_dir(cfg) / "operators.json", report)


def maps_step(cfg: DictConfig) -> Path:
    """The templates' pairwise unsupervised maps (and, for unsupervised maps, every frame's map to
    its template with its geodesic error against the true identity, and the template's map to
    every frame that the encoder's pooling uses, warmed in the cache); a report."""
    import torch

    from meshae.correspondence.collection import template_map
    from meshae.correspondence.maps import p2p_to_fmap

    model, members = _model_and_members(cfg)
    trained = [m.name for m in members if not m.test_only]
    pairs = {}
    for source in trained:
        for target in trained:
            if source == target:
                continue
            began = time.perf_counter()
            template_map(model._shape(source), model._shape(target), model.map_params)
            pairs[f"{source}->{target}"] = {"seconds": time.perf_counter() - began}
    for source in trained:  # cycle consistency ||C_ts C_st - I|| / ||I|| of every pair
        for target in trained:
            if source < target:
                a, b = model._shape(source), model._shape(target)
                c_st = p2p_to_fmap(a.basis, b.basis, template_map(a, b, model.map_params), model.k1, model.k1)
                c_ts = p2p_to_fmap(b.basis, a.basis, template_map(b, a, model.map_params), model.k1, model.k1)
                residual = np.linalg.norm(c_ts @ c_st - np.eye(model.k1)) / np.sqrt(model.k1)
                pairs[f"{source}->{target}"]["cycle_residual"] = float(residual)
    report: dict[str, Any] = {"maps": model.map_mode, "map_params": model.map_params,
                              "frame_map_params": model.frame_map_params, "templates": pairs}
    if model.map_mode == "unsupervised":
        report["frames"] = {m.name: model.frame_map_errors(torch.as_tensor(m.inputs(model.input_kind)), m.name)
                            for m in members}
        report["pooling_maps"] = {m.name: model.warm_pooling_maps(torch.as_tensor(m.inputs(model.input_kind)), m.name)
                                  for m in members}
    return _write(context_dir(cfg) / "maps.json", report)


def basis_step(cfg: DictConfig) -> Path:
    """The CCLB of the training connectivities (cached on disk); its report."""
    model, members = _model_and_members(cfg)
    report = model.build_cclb([m.name for m in members if not m.test_only])
    return _write(context_dir(cfg) / "basis.json", report)


def run_cclb_job(smk: Any, stage: str) -> None:
    """A Snakemake job of one CCLB stage (``workflow/scripts/cclb_<stage>.py``)."""
    import sys

    from meshae.run.config import compose_config
    from meshae.run.snakemake_job import job_scope

    if stage not in STAGES:
        raise ValueError(f"stage must be one of {STAGES}, got {stage!r}")
    with job_scope(smk):
        overrides = [*smk.params.overrides, f"paths.results={smk.config['results'].rstrip('/')}",
                     *smk.config.get("overrides", [])]
        cfg = compose_config(overrides)
        if context_hash(cfg) != smk.wildcards.context:
            sys.exit(f"cclb_{stage}: the job composed context {context_hash(cfg)}, its output names {smk.wildcards.context}")
        {"operators": operators_step, "maps": maps_step, "basis": basis_step}[stage](cfg)


def context_outputs(spec, results: str) -> dict[str, str]:
    """``{"cclb_basis": <path>}`` for a planned run (a RunSpec) of a CCLB-AE (the train rule's extra
    input), else ``{}``."""
    if spec.cclb_context is None:
        return {}
    return {"cclb_basis": str(context_dir_of(results, spec.dataset, spec.model, spec.cclb_context) / "basis.json")}


def find_context_overrides(dataset: str, model: str, context: str, specs) -> list[str]:
    """The overrides of a planned run (``specs``: RunSpecs) whose context is ``context``."""
    for spec in specs:
        if (spec.dataset, spec.model, spec.cclb_context) == (dataset, model, context):
            return spec.overrides
    raise ValueError(f"no planned run of {dataset}/{model} has the CCLB context {context}")
