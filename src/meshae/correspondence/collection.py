"""The collection context of the CCLB-AE (§5.3.2): maps between the connectivities' templates,
their functional-map network and CCLB, and the attachment of frames and unseen shapes to it.

* :func:`template_map` — an unsupervised p2p map between two templates (§5.3.3: descriptors
  refined by ZoomOut, :func:`meshae.correspondence.maps.unsupervised_p2p_map`), cached on disk
  by the content of both meshes and the settings.
* :func:`collection_cclb` — the fully connected functional-map network over the templates of
  the training connectivities (both directions of every pair, from the p2p maps) and its
  canonical consistent latent basis (Algorithm 1), cached on disk by content.
* :func:`attach_to_reference` — ``Ỹ_s = C_{r→s} Ỹ_r`` for a shape outside the network (an unseen
  connectivity), from its map to the reference template ``r`` (the authors' treatment of test
  shapes, ``DISCO-AE`` ``extend_FMN_by_p2p``; §5.3.2).
* :func:`frame_latent_basis` — the same for a frame of a known connectivity: with the true
  correspondence (the identity within a sequence) ``C_{t→i} = Φ_iᵀ M_i Φ_t``, else from an
  unsupervised map template → frame (Table 8.8).

Functional maps follow :mod:`meshae.correspondence.maps`: ``C_ab`` takes coefficients on ``a``
to ``b``, ``(k_b, k_a)``; ``p2p_ab[j]`` is the vertex of ``a`` matched to vertex ``j`` of ``b``.
"""

from __future__ import annotations

import itertools
import logging
import time
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from meshae.correspondence.maps import p2p_to_fmap, unsupervised_p2p_map
from meshae.geometry.spectral import SpectralBasis
from meshae.paths import cache_dir
from meshae.utils.cache import NpzCache, content_hash

__all__ = ["CollectionShape", "CCLBResult", "template_map", "collection_cclb", "attach_to_reference",
           "frame_latent_basis", "DEFAULT_MAP_PARAMS"]

log = logging.getLogger(__name__)

COLLECTION_CACHE_VERSION = 1
# settings added after maps were cached (the deformation refinement, off; the samples' seed; the
# coordinates among the descriptors, none; the ZoomOut's direction, forward): left
# out of the cache keys while at these defaults, so that the maps (and CCLBs) computed before them
# keep their keys
LATER_MAP_PARAMS: dict[str, Any] = {"deform_k": None, "deform_weight": 1.0, "deform_iterations": 1, "sample_seed": 0,
                                      "xyz_descriptors": 0, "reverse_zoomout": False}
# descriptors -> k_init map -> ZoomOut to k_final (the authors refine 50 -> 128 by ZoomOut);
# the keyword arguments of meshae.correspondence.maps.unsupervised_p2p_map
DEFAULT_MAP_PARAMS: dict[str, Any] = {"k_init": 30, "k_final": 100, "descriptors": "wks", "n_descr": 100,
                                      "descr_step": 5, "zoomout_step": 5, "zoomout_samples": 2000,
                                      "init": "descriptors", "refine": True, **LATER_MAP_PARAMS}


@dataclass(frozen=True)
class CollectionShape:
    """A mesh of the collection: its key, normalized vertices ``(n, 3)``, faces and a spectral
    basis of at least ``k1`` eigenpairs (M-orthonormal)."""

    key: str
    vertices: np.ndarray
    faces: np.ndarray
    basis: SpectralBasis


@dataclass
class CCLBResult:
    """Algorithm 1's output over a collection of templates.

    Attributes:
        latent_bases: ``{key: Ỹ (k1, k2)}``.
        eigenvalues: ``Λ_0 (k2,)``, the spectrum of the latent (limit) shape.
        report: settings and diagnostics (map times, consistency residuals) for the run's log.
    """

    latent_bases: dict[str, np.ndarray]
    eigenvalues: np.ndarray
    report: dict[str, Any] = field(default_factory=dict)


def _map_settings(map_params: Mapping[str, Any] | None) -> dict[str, Any]:
    unknown = sorted(set(map_params or {}) - set(DEFAULT_MAP_PARAMS))
    if unknown:
        raise ValueError(f"unknown map_params {unknown}; known: {sorted(DEFAULT_MAP_PARAMS)}")
    return {**DEFAULT_MAP_PARAMS, **dict(map_params or {})}


def _keyed_settings(params: Mapping[str, Any]) -> dict[str, Any]:
    """``params`` as they enter cache keys: the :data:`LATER_MAP_PARAMS` at their defaults left out."""
    return {key: value for key, value in params.items()
            if not (key in LATER_MAP_PARAMS and value == LATER_MAP_PARAMS[key])}


def template_map_key(source: CollectionShape, target: CollectionShape, map_params: Mapping[str, Any] | None = None) -> str:
    """The cache key of :func:`template_map`: both meshes' content and the map settings."""
    params = _keyed_settings(_map_settings(map_params))
    return content_hash(source.vertices, source.faces, target.vertices, target.faces,
                        params={**params, "version": COLLECTION_CACHE_VERSION})


def template_map(source: CollectionShape, target: CollectionShape, map_params: Mapping[str, Any] | None = None) -> np.ndarray:
    """Unsupervised ``p2p_st`` (one source vertex per target vertex), cached on disk."""
    params = _map_settings(map_params)
    key = template_map_key(source, target, params)

    def compute() -> dict[str, np.ndarray]:
        began = time.perf_counter()
        result = unsupervised_p2p_map(source.vertices, source.faces, target.vertices, target.faces, **params)
        log.info("unsupervised map %s -> %s (%d -> %d vertices) in %.1f s", source.key, target.key,
                 source.vertices.shape[0], target.vertices.shape[0], time.perf_counter() - began)
        return {"p2p": result.p2p.astype(np.int64)}

    return NpzCache(cache_dir(), "cclb_maps").get_or_compute(key, compute)["p2p"]


def _fmap(source: CollectionShape, target: CollectionShape, k1: int, map_params) -> np.ndarray:
    """``C_st (k1, k1)`` from the unsupervised p2p map."""
    p2p = template_map(source, target, map_params)
    return p2p_to_fmap(source.basis, target.basis, p2p, k_source=k1, k_target=k1)


def collection_cclb(shapes: Sequence[CollectionShape], k1: int, k2: int,
                    map_params: Mapping[str, Any] | None = None) -> CCLBResult:
    """The CCLB (Algorithm 1) of a fully connected functional-map network over ``shapes``.

    A single shape needs no maps: its CCLB is its first ``k2`` eigenfunctions (``Ỹ = I_{k1×k2}``,
    Algorithm 1 on one node).
    """
    from meshae.correspondence.network import (FunctionalMapNetwork, canonical_consistent_latent_basis,
                                               consistency_residual)

    if not shapes:
        raise ValueError("collection_cclb: no shapes")
    if len({shape.key for shape in shapes}) != len(shapes):
        raise ValueError(f"collection_cclb: duplicate keys in {[shape.key for shape in shapes]}")
    params = _map_settings(map_params)
    key = content_hash(*[array for shape in shapes for array in (shape.vertices, shape.faces)],
                       params={"keys": [s.key for s in shapes], "k1": k1, "k2": k2, "maps": _keyed_settings(params),
                               "version": COLLECTION_CACHE_VERSION})

    def compute() -> dict[str, np.ndarray]:
        began = time.perf_counter()
        network = FunctionalMapNetwork([s.basis for s in shapes], names=[s.key for s in shapes])
        for i, j in itertools.combinations(range(len(shapes)), 2):
            network.add_edge(i, j, _fmap(shapes[i], shapes[j], k1, params), _fmap(shapes[j], shapes[i], k1, params))
        result = canonical_consistent_latent_basis(network, k1=k1, k2=k2)
        arrays = {f"Y/{s.key}": bases for s, bases in zip(shapes, result.Y)}
        arrays["eigenvalues"] = result.evals
        arrays["seconds"] = np.asarray(time.perf_counter() - began)
        arrays["residual"] = np.asarray(consistency_residual(network, result.Y) if network.edges else 0.0)
        return arrays

    arrays = NpzCache(cache_dir(), "cclb_basis").get_or_compute(key, compute)
    report = {"keys": [s.key for s in shapes], "k1": k1, "k2": k2, "maps": params,
              "seconds": float(arrays["seconds"]), "consistency_residual": float(arrays["residual"]),
              "eigenvalues": arrays["eigenvalues"].tolist()}
    return CCLBResult({s.key: arrays[f"Y/{s.key}"] for s in shapes}, arrays["eigenvalues"], report)


def attach_to_reference(reference: CollectionShape, reference_basis: np.ndarray, shape: CollectionShape, k1: int,
                        map_params: Mapping[str, Any] | None = None) -> np.ndarray:
    """``Ỹ_s = C_{r→s} Ỹ_r`` for a shape outside the network, from the unsupervised map r → s."""
    return _fmap(reference, shape, k1, map_params) @ reference_basis


def frame_latent_basis(template: CollectionShape, template_basis: np.ndarray, frame: CollectionShape, k1: int,
                       maps: str = "supervised", map_params: Mapping[str, Any] | None = None) -> np.ndarray:
    """``Ỹ_i = C_{t→i} Ỹ_t`` of a frame of the template's connectivity.

    ``maps="supervised"``: the identity correspondence, ``C_{t→i} = Φ_iᵀ M_i Φ_t``.
    ``"unsupervised"``: ``C_{t→i}`` from the unsupervised map template → frame (settings
    ``map_params``). The map frame → template that carries the frame to the template for the
    losses (``Π V``, §5.3.4) is :func:`template_map` ``(frame, template)``.
    """
    if frame.faces.shape != template.faces.shape:
        raise ValueError(f"frame {frame.key!r} has {frame.faces.shape[0]} faces, its template {template.faces.shape[0]}")
    if maps == "supervised":
        identity = np.arange(frame.vertices.shape[0])
        return p2p_to_fmap(template.basis, frame.basis, identity, k_source=k1, k_target=k1) @ template_basis
    if maps == "unsupervised":
        return _fmap(template, frame, k1, map_params) @ template_basis
    raise ValueError(f"maps must be 'supervised' or 'unsupervised', got {maps!r}")
