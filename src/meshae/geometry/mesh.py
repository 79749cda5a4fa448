"""The ``Mesh`` type: a triangular surface mesh (Definition 1, §2.1), optionally with frames.

A ``Mesh`` holds ``vertices (n, 3)`` and ``faces (m, 3)``; ``frames (T, n, 3)`` are further
vertex positions of the same connectivity (a sequence, or a collection in 1-to-1
correspondence). Construction validates the arrays and raises :class:`MeshDataError` naming
the source and the fault, so that no later stage computes on a broken mesh silently.
Degenerate faces and duplicate vertices are *not* errors here (real data has them); see
:func:`meshae.geometry.checks.check_mesh`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from meshae.errors import MeshDataError


def validate_arrays(
    vertices: np.ndarray, faces: np.ndarray, source: str | Path | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Check shapes, finiteness and index range; return float64 vertices and int64 faces.

    ``vertices`` may be ``(n, 3)`` or ``(T, n, 3)``.
    """
    vertices = np.asarray(vertices)
    faces = np.asarray(faces)
    if vertices.ndim not in (2, 3) or vertices.shape[-1] != 3:
        raise MeshDataError(f"vertices must have shape (n, 3) or (T, n, 3), got {vertices.shape}", source)
    if vertices.shape[-2] == 0:
        raise MeshDataError("mesh has no vertices", source)
    if not np.issubdtype(vertices.dtype, np.number):
        raise MeshDataError(f"vertex coordinates must be numbers, got dtype {vertices.dtype}", source)
    finite = np.isfinite(vertices)
    if not finite.all():
        bad = np.argwhere(~finite.all(axis=-1))
        where = ", ".join(str(tuple(int(i) for i in idx)) for idx in bad[:5])
        raise MeshDataError(
            f"{len(bad)} vertices have NaN or infinite coordinates (first at index {where})", source
        )
    if faces.size == 0:
        raise MeshDataError("mesh has no faces", source)
    if faces.ndim != 2 or faces.shape[1] != 3:
        raise MeshDataError(f"faces must have shape (m, 3) (triangles), got {faces.shape}", source)
    if not np.issubdtype(faces.dtype, np.integer):
        if np.issubdtype(faces.dtype, np.floating) and np.all(np.mod(faces, 1) == 0):
            faces = faces.astype(np.int64)
        else:
            raise MeshDataError(f"face indices must be integers, got dtype {faces.dtype}", source)
    n = vertices.shape[-2]
    lo, hi = int(faces.min()), int(faces.max())
    if lo < 0 or hi >= n:
        bad_face = int(np.argmax((faces < 0).any(axis=1) | (faces >= n).any(axis=1)))
        raise MeshDataError(
            f"face indices out of range: face {bad_face} is {faces[bad_face].tolist()}, "
            f"but there are {n} vertices (valid indices 0..{n - 1})",
            source,
        )
    return vertices.astype(np.float64, copy=False), faces.astype(np.int64, copy=False)


def _is_torch(x) -> bool:
    return type(x).__module__.split(".")[0] == "torch"


def triangle_cross(corners):
    """``(c1 - c0) x (c2 - c0)`` of triangles given by their corners ``(..., 3, 3)``: ``(..., 3)``.

    The right-hand face normal scaled by twice the triangle's area. numpy arrays or torch
    tensors (then ``torch.linalg.cross``, differentiable); the numpy product is written out
    component-wise (the same operations as ``np.cross``, which is slow on small batches).
    This and :func:`triangle_areas` are the one place face areas are computed.
    """
    u = corners[..., 1, :] - corners[..., 0, :]
    v = corners[..., 2, :] - corners[..., 0, :]
    if _is_torch(corners):
        import torch

        return torch.linalg.cross(u, v, dim=-1)
    return np.stack(
        [
            u[..., 1] * v[..., 2] - u[..., 2] * v[..., 1],
            u[..., 2] * v[..., 0] - u[..., 0] * v[..., 2],
            u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0],
        ],
        axis=-1,
    )


def triangle_areas(corners):
    """Areas ``(...)`` of triangles given by their corners ``(..., 3, 3)`` (numpy or torch)."""
    cross = triangle_cross(corners)
    if _is_torch(cross):
        return 0.5 * cross.norm(dim=-1)
    return 0.5 * np.linalg.norm(cross, axis=-1)


def face_areas(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """``(m,)`` triangle areas of a mesh (``(T, m)`` for ``(T, n, 3)`` vertices), float64."""
    vertices = np.asarray(vertices, dtype=np.float64)
    return triangle_areas(vertices[..., np.asarray(faces), :])  # corners (..., m, 3, 3)


def vertex_areas(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Barycentric vertex areas ``(n,)`` (``(T, n)`` for ``(T, n, 3)`` vertices), §8.1.

    ``a_i = 1/3 sum of the areas of the faces incident to vertex i``; unreferenced vertices get 0.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    face_area = face_areas(vertices, faces)  # (..., m)
    n, m = vertices.shape[-2], faces.shape[0]
    incidence = sp.csr_matrix(
        (np.full(3 * m, 1.0 / 3.0), (faces.reshape(-1), np.repeat(np.arange(m), 3))), shape=(n, m)
    )
    lead = face_area.shape[:-1]
    return (incidence @ face_area.reshape(-1, m).T).T.reshape(*lead, n)


@dataclass(frozen=True, eq=False)
class Mesh:
    """Triangle mesh with optional frames of the same connectivity.

    Attributes:
        vertices: ``(n, 3)`` float64 positions (the reference pose / first frame).
        faces: ``(m, 3)`` int64 vertex indices, counter-clockwise seen from outside.
        frames: optional ``(T, n, 3)`` float64 positions per frame.
        name: a label for messages and file names.
    """

    vertices: np.ndarray
    faces: np.ndarray
    frames: np.ndarray | None = None
    name: str = ""
    source: str | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        vertices, faces = validate_arrays(self.vertices, self.faces, self.source or self.name or None)
        if vertices.ndim != 2:
            raise MeshDataError(
                f"Mesh.vertices must be (n, 3); pass a sequence as frames=, got {vertices.shape}",
                self.source or self.name or None,
            )
        object.__setattr__(self, "vertices", vertices)
        object.__setattr__(self, "faces", faces)
        if self.frames is not None:
            frames, _ = validate_arrays(self.frames, faces, self.source or self.name or None)
            if frames.ndim == 2:
                frames = frames[None]
            if frames.shape[1] != vertices.shape[0]:
                raise MeshDataError(
                    f"frames have {frames.shape[1]} vertices but the mesh has {vertices.shape[0]}: "
                    "frames must share the mesh's connectivity",
                    self.source or self.name or None,
                )
            object.__setattr__(self, "frames", frames)

    @property
    def n_vertices(self) -> int:
        return int(self.vertices.shape[0])

    @property
    def n_faces(self) -> int:
        return int(self.faces.shape[0])

    @property
    def n_frames(self) -> int:
        return 0 if self.frames is None else int(self.frames.shape[0])

    def with_vertices(self, vertices: np.ndarray, name: str | None = None) -> "Mesh":
        """A mesh of the same connectivity at new positions (frames dropped)."""
        return Mesh(vertices, self.faces, name=self.name if name is None else name, source=self.source)

    def frame(self, t: int) -> "Mesh":
        """Frame ``t`` as a mesh of its own."""
        if self.frames is None:
            raise IndexError(f"mesh {self.name!r} has no frames")
        return self.with_vertices(self.frames[t], name=f"{self.name}[{t}]")

    def to_trimesh(self):
        import trimesh

        return trimesh.Trimesh(self.vertices, self.faces, process=False, validate=False)

    def __repr__(self) -> str:
        frames = f", frames={self.n_frames}" if self.frames is not None else ""
        return f"Mesh(name={self.name!r}, n_vertices={self.n_vertices}, n_faces={self.n_faces}{frames})"
