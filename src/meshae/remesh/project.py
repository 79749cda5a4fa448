"""Projecting points onto a triangle surface with barycentric coordinates, §7.2 (iii), §6.2.4.

:func:`project_to_surface` finds, for every point, the closest point of a triangle mesh, the
face it lies on and its barycentric coordinates there. The closest point and face come from
libigl's AABB tree (``igl.point_mesh_squared_distance``), the coordinates from
``igl.barycentric_coordinates``. That function returns NaN for degenerate (zero-area)
triangles, which real meshes contain (e.g. the GALLOP semi-regular frames have 16–50); for
those the closest point lies on one of the triangle's segments, and its coordinates are
computed here on the closest non-degenerate segment (or the first corner if the triangle
collapsed to a point).

Multi-part meshes: with ``point_parts`` and ``face_parts`` every point is projected only onto
the faces of its own part (one AABB tree per part), so that a point of one part never lands on
a neighbouring part that happens to be closer (thin parts close together, §7.2 iii on
multi-part meshes); the face indices returned still refer to the whole mesh.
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


def project_to_surface(
    points: np.ndarray,
    vertices: np.ndarray,
    faces: np.ndarray,
    source: str | None = None,
    *,
    point_parts: np.ndarray | None = None,
    face_parts: np.ndarray | None = None,
) -> SurfaceProjection:
    """Closest points of ``points (n, 3)`` on the mesh ``(vertices, faces)`` with barycentrics.

    Args:
        point_parts, face_parts: optional integer part labels ``(n,)`` of the points and
            ``(m,)`` of the faces (given together): a point of part ``p >= 0`` is projected onto
            the faces labelled ``p`` only; points labelled ``-1`` onto the whole mesh.

    Raises:
        MeshDataError: NaN/inf or malformed points or mesh, malformed part labels, or a part of
            the points that has no face (naming ``source``).
    """
    vertices, faces = validate_arrays(vertices, faces, source)
    if vertices.ndim != 2:
        raise MeshDataError(f"project_to_surface: mesh vertices must be (n, 3), got {vertices.shape}", source)
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise MeshDataError(f"project_to_surface: points must be (k, 3), got {points.shape}", source)
    if not np.isfinite(points).all():
        raise MeshDataError("project_to_surface: points contain NaN or infinite coordinates", source)
    if (point_parts is None) != (face_parts is None):
        raise MeshDataError("project_to_surface: point_parts and face_parts must be given together", source)
    if point_parts is None:
        squared, face_index, closest = _closest(points, vertices, faces)
    else:
        point_parts = np.asarray(point_parts, dtype=np.int64).reshape(-1)
        face_parts = np.asarray(face_parts, dtype=np.int64).reshape(-1)
        if len(point_parts) != len(points) or len(face_parts) != len(faces):
            raise MeshDataError(
                f"project_to_surface: {len(point_parts)} point labels for {len(points)} points, "
                f"{len(face_parts)} face labels for {len(faces)} faces", source,
            )
        squared = np.empty(len(points))
        face_index = np.empty(len(points), dtype=np.int64)
        closest = np.empty_like(points)
        for part in np.unique(point_parts):
            rows = np.flatnonzero(point_parts == part)
            allowed = np.arange(len(faces)) if part < 0 else np.flatnonzero(face_parts == part)
            if len(allowed) == 0:
                raise MeshDataError(
                    f"project_to_surface: {len(rows)} points belong to part {int(part)}, which has no faces", source
                )
            squared[rows], local, closest[rows] = _closest(points[rows], vertices, faces[allowed])
            face_index[rows] = allowed[local]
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


def _closest(points: np.ndarray, vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """libigl's closest points: squared distances, face ids (into ``faces``), closest points."""
    import igl

    squared, face_index, closest = igl.point_mesh_squared_distance(
        np.ascontiguousarray(points), np.ascontiguousarray(vertices), np.ascontiguousarray(faces)
    )
    return (np.asarray(squared, dtype=np.float64).reshape(-1), np.asarray(face_index, dtype=np.int64).reshape(-1),
            np.asarray(closest, dtype=np.float64).reshape(-1, 3))
