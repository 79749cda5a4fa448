"""Projecting points onto a triangle surface with barycentric coordinates, §7.2 (iii), §6.2.4.

:func:`project_to_surface` finds, for every point, the closest point of a triangle mesh, the
face it lies on and its barycentric coordinates there. The closest point and face come from
libigl's AABB tree (``igl.point_mesh_squared_distance``), the coordinates from
``igl.barycentric_coordinates``. That function returns NaN for degenerate (zero-area)
triangles, which real meshes contain (e.g. the GALLOP semi-regular frames have 16–50); for
those the closest point lies on one of the triangle's segments, and its coordinates are
computed here on the closest non-degenerate segment (or the first corner if the triangle
collapsed to a point).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from meshae.errors import MeshDataError
from meshae.geometry.mesh import triangle_areas, validate_arrays

__all__ = ["SurfaceProjection", "project_to_surface", "barycentric_coordinates"]


@dataclass(frozen=True)
class SurfaceProjection:
    """Closest surface points of a set of query points.

    Attributes:
        points: ``(n, 3)`` closest points on the surface.
        face_index: ``(n,)`` face each closest point lies on.
        barycentric: ``(n, 3)`` coordinates w.r.t. that face's corners (non-negative, rows sum 1),
            so ``points = Σ_k barycentric[:, k] * vertices[faces[face_index, k]]``.
        distance: ``(n,)`` Euclidean distance of each query point to the surface.
    """

    points: np.ndarray
    face_index: np.ndarray
    barycentric: np.ndarray
    distance: np.ndarray


def barycentric_coordinates(points: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Barycentric coordinates ``(n, 3)`` of points in triangles ``(a, b, c)`` (each ``(n, 3)``).

    Uses ``igl.barycentric_coordinates``; rows it cannot solve (degenerate triangles give NaN)
    get the coordinates of the closest point on the triangle's closest segment. Coordinates
    are clipped to ``[0, 1]`` and renormalized (the points are closest points, so they lie in
    the triangle up to rounding).
    """
    import igl

    arrays = [np.ascontiguousarray(x, dtype=np.float64) for x in (points, a, b, c)]
    coords = np.asarray(igl.barycentric_coordinates(*arrays), dtype=np.float64).reshape(-1, 3)
    points, a, b, c = arrays
    bad = ~np.isfinite(coords).all(axis=1)
    if not bad.all():  # a triangle of tiny but non-zero area can give huge coordinates too
        area2 = 2.0 * triangle_areas(np.stack([a, b, c], axis=1))
        scale2 = np.maximum.reduce([((b - a) ** 2).sum(1), ((c - b) ** 2).sum(1), ((a - c) ** 2).sum(1)])
        bad |= area2 <= 1e-12 * np.maximum(scale2, np.finfo(float).tiny)
    if bad.any():
        coords[bad] = _segment_coordinates(points[bad], a[bad], b[bad], c[bad])
    coords = np.clip(coords, 0.0, 1.0)
    sums = coords.sum(axis=1, keepdims=True)
    return coords / np.where(sums > 0, sums, 1.0)


def _segment_coordinates(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Coordinates of the closest point on the closest of the segments ab, bc, ca (vectorized)."""
    corners = np.stack([a, b, c], axis=1)  # (k, 3, 3)
    starts, ends = corners, np.roll(corners, -1, axis=1)  # segments (0,1), (1,2), (2,0)
    direction = ends - starts
    length2 = (direction**2).sum(-1)
    t = np.where(length2 > 0, ((p[:, None] - starts) * direction).sum(-1) / np.where(length2 > 0, length2, 1), 0.0)
    t = np.clip(t, 0.0, 1.0)
    closest = starts + t[..., None] * direction
    best = np.argmin(((p[:, None] - closest) ** 2).sum(-1), axis=1)
    rows = np.arange(len(p))
    t_best = t[rows, best]
    coords = np.zeros((len(p), 3))
    coords[rows, best] = 1.0 - t_best
    coords[rows, (best + 1) % 3] += t_best
    return coords


def project_to_surface(points: np.ndarray, vertices: np.ndarray, faces: np.ndarray, source: str | None = None) -> SurfaceProjection:
    """Closest points of ``points (n, 3)`` on the mesh ``(vertices, faces)`` with barycentrics.

    Raises:
        MeshDataError: NaN/inf or malformed points or mesh (naming ``source``).
    """
    import igl

    vertices, faces = validate_arrays(vertices, faces, source)
    if vertices.ndim != 2:
        raise MeshDataError(f"project_to_surface: mesh vertices must be (n, 3), got {vertices.shape}", source)
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise MeshDataError(f"project_to_surface: points must be (k, 3), got {points.shape}", source)
    if not np.isfinite(points).all():
        raise MeshDataError("project_to_surface: points contain NaN or infinite coordinates", source)
    squared, face_index, closest = igl.point_mesh_squared_distance(
        np.ascontiguousarray(points), np.ascontiguousarray(vertices), np.ascontiguousarray(faces)
    )
    face_index = np.asarray(face_index, dtype=np.int64).reshape(-1)
    corners = vertices[faces[face_index]]
    barycentric = barycentric_coordinates(closest, corners[:, 0], corners[:, 1], corners[:, 2])
    # the surface point is re-evaluated from the coordinates, so that points == B @ V exactly
    surface_points = np.einsum("nk,nkd->nd", barycentric, corners)
    return SurfaceProjection(
        points=surface_points,
        face_index=face_index,
        barycentric=barycentric,
        distance=np.sqrt(np.maximum(np.asarray(squared).reshape(-1), 0.0)),
    )
