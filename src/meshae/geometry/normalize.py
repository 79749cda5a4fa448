"""Coordinate normalizations of §8.1, each with its inverse.

* CoSMA: "normalize the 3D coordinates of each mesh to range [-1, 1] relative to the
  coordinates' ratio" -- :func:`normalize_to_unit_cube` (one mesh ``(n, 3)`` or a whole
  sequence ``(T, n, 3)`` with one global transform). ``method="minmax"`` is the formula of
  the GALLOP files, ``2 (x - min) / (max - min) - 1`` with the scalar global min and max
  over all coordinates (their ``norm_min`` / ``norm_max``); ``method="centered"`` centres
  the bounding box and maps its largest extent to [-1, 1].
* CCLB-AE / DiffusionNet: "normalized to unit area and centered to zero concerning the
  average of the vertex areas" -- :func:`normalize_unit_area`.

All transforms are ``normalized = (x - center) * scale`` with broadcastable ``center`` and
``scale``; :class:`NormalizationParams` applies and inverts them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from meshae.errors import MeshDataError
from meshae.geometry.mesh import vertex_areas  # re-exported: the one implementation is in mesh.py

__all__ = [
    "NormalizationParams",
    "normalize_to_unit_cube",
    "minmax_params",
    "normalize_unit_area",
    "vertex_areas",
]


@dataclass(frozen=True)
class NormalizationParams:
    """``normalized = (x - center) * scale``; arrays broadcast against ``(..., n, 3)``."""

    center: np.ndarray
    scale: np.ndarray

    def apply(self, vertices: np.ndarray) -> np.ndarray:
        return (np.asarray(vertices, dtype=np.float64) - self.center) * self.scale

    def invert(self, normalized: np.ndarray) -> np.ndarray:
        return np.asarray(normalized, dtype=np.float64) / self.scale + self.center


def _check_coordinates(vertices: np.ndarray) -> np.ndarray:
    vertices = np.asarray(vertices, dtype=np.float64)
    if vertices.ndim not in (2, 3) or vertices.shape[-1] != 3:
        raise MeshDataError(f"vertices must have shape (n, 3) or (T, n, 3), got {vertices.shape}")
    if vertices.size == 0:
        raise MeshDataError("cannot normalize an empty vertex array")
    if not np.isfinite(vertices).all():
        raise MeshDataError("cannot normalize vertices with NaN or infinite coordinates")
    return vertices


def minmax_params(norm_min: float, norm_max: float) -> NormalizationParams:
    """Transform of ``2 (x - norm_min) / (norm_max - norm_min) - 1`` (the GALLOP files' formula)."""
    if not norm_max > norm_min:
        raise ValueError(f"norm_max ({norm_max}) must exceed norm_min ({norm_min})")
    center = np.full(3, 0.5 * (norm_min + norm_max))
    return NormalizationParams(center=center, scale=np.asarray(2.0 / (norm_max - norm_min)))


def normalize_to_unit_cube(
    vertices: np.ndarray, keep_aspect: bool = True, method: str = "centered"
) -> tuple[np.ndarray, NormalizationParams]:
    """Map one mesh ``(n, 3)`` or a sequence ``(T, n, 3)`` (one global transform) into [-1, 1] (§8.1).

    Args:
        keep_aspect: one scale for all axes (the largest extent fills [-1, 1]); with False
            every axis is stretched to [-1, 1] (``method="centered"`` only).
        method: ``"centered"``: bounding-box centre to 0, largest extent to [-1, 1].
            ``"minmax"``: the GALLOP formula with the scalar global min/max over all
            coordinates, so the result spans [-1, 1] over all coordinates together and
            the shared files' ``norm_min`` / ``norm_max`` are those min and max.
    """
    vertices = _check_coordinates(vertices)
    flat = vertices.reshape(-1, 3)
    if method == "minmax":
        if not keep_aspect:
            raise ValueError("method='minmax' always keeps the aspect ratio (one scalar min/max)")
        low, high = float(flat.min()), float(flat.max())
        if not high > low:
            raise MeshDataError("all coordinates are equal: cannot normalize")
        params = minmax_params(low, high)
    elif method == "centered":
        low, high = flat.min(axis=0), flat.max(axis=0)
        extent = high - low
        if keep_aspect:
            largest = float(extent.max())
            if largest <= 0:
                raise MeshDataError("all vertices coincide: cannot normalize")
            scale = np.asarray(2.0 / largest)
        else:
            if np.any(extent <= 0):
                raise MeshDataError(f"mesh is flat along an axis (extent {extent.tolist()}): use keep_aspect=True")
            scale = 2.0 / extent
        params = NormalizationParams(center=0.5 * (low + high), scale=scale)
    else:
        raise ValueError(f"unknown method {method!r}: use 'centered' or 'minmax'")
    return params.apply(vertices), params


def normalize_unit_area(
    vertices: np.ndarray, faces: np.ndarray
) -> tuple[np.ndarray, NormalizationParams]:
    """Scale to total surface area 1, centred at the vertex-area-weighted mean (§8.1).

    The DiffusionNet convention used by the CCLB-AE: ``center = sum_i a_i v_i / sum_i a_i``
    with barycentric vertex areas ``a_i``, ``scale = 1 / sqrt(total area)``. A sequence
    ``(T, n, 3)`` is normalized frame by frame (``center (T, 1, 3)``, ``scale (T, 1, 1)``).
    """
    vertices = _check_coordinates(vertices)
    faces = np.asarray(faces, dtype=np.int64)
    areas = vertex_areas(vertices, faces)  # (..., n)
    total = areas.sum(axis=-1, keepdims=True)  # (..., 1)
    if np.any(total <= 0):
        raise MeshDataError("mesh has zero total area: cannot normalize to unit area")
    center = (areas[..., None] * vertices).sum(axis=-2, keepdims=True) / total[..., None]
    scale = 1.0 / np.sqrt(total)[..., None]
    if vertices.ndim == 2:
        center, scale = center[0], scale[0, 0]
    params = NormalizationParams(center=center, scale=np.asarray(scale))
    return params.apply(vertices), params
