"""Barycentric parametrizations between a semi-regular and an irregular mesh, §6.2.4.

Two maps, each "points of one mesh written as barycentric combinations on faces of the other":

* ``sr_on_ir`` — every SR vertex projected onto the irregular template (closest face +
  barycentric coordinates). Applied to other frames of the irregular connectivity it moves the
  SR mesh with them (:func:`transfer_to_frames`): the SR remeshing of a whole sequence.
* ``ir_on_sr`` — every irregular vertex projected onto the SR surface. Applied to SR vertex
  values (e.g. a CoSMA reconstruction) it gives values on the irregular mesh (:func:`sr_to_ir`),
  where the reconstruction error is measured (§7.2.3, §8.2).

Both are sparse ``(n_points, n_vertices)`` matrices with three entries per row; they are applied
with fancy indexing and ``einsum`` on any leading batch/frame dimensions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from meshae.remesh.project import SurfaceProjection, project_to_surface

__all__ = ["BarycentricMap", "Parametrization", "parametrize", "transfer_to_frames", "sr_to_ir", "ir_to_sr"]


@dataclass(frozen=True)
class BarycentricMap:
    """Points expressed on faces of a target mesh: ``p_i = Σ_k B[i, k] · v_{F[f_i, k]}``.

    Attributes:
        face_index: ``(n_points,)`` target face of each point.
        barycentric: ``(n_points, 3)`` coordinates on that face.
        target_faces: ``(m, 3)`` faces of the target mesh.
        n_target_vertices: number of target vertices (the length of the value arrays it accepts).
    """

    face_index: np.ndarray
    barycentric: np.ndarray
    target_faces: np.ndarray
    n_target_vertices: int

    @property
    def n_points(self) -> int:
        return int(self.face_index.shape[0])

    @property
    def corner_vertices(self) -> np.ndarray:
        """``(n_points, 3)`` target vertex ids the coordinates refer to."""
        return self.target_faces[self.face_index]

    @classmethod
    def from_projection(cls, projection: SurfaceProjection, target_faces: np.ndarray, n_target_vertices: int) -> "BarycentricMap":
        return cls(
            np.asarray(projection.face_index, dtype=np.int64),
            np.asarray(projection.barycentric, dtype=np.float64),
            np.asarray(target_faces, dtype=np.int64),
            int(n_target_vertices),
        )

    def apply(self, values: np.ndarray) -> np.ndarray:
        """Interpolate target vertex values ``(..., n_target, d)`` at the points: ``(..., n_points, d)``."""
        values = np.asarray(values)
        if values.ndim < 2 or values.shape[-2] != self.n_target_vertices:
            raise ValueError(
                f"BarycentricMap.apply: expected values of shape (..., {self.n_target_vertices}, d), got {values.shape}"
            )
        corners = values[..., self.corner_vertices, :]  # (..., n_points, 3, d)
        return np.einsum("...nkd,nk->...nd", corners, self.barycentric.astype(values.dtype, copy=False))

    def matrix(self) -> sp.csr_matrix:
        """The map as a sparse ``(n_points, n_target)`` matrix (rows sum to 1)."""
        rows = np.repeat(np.arange(self.n_points), 3)
        return sp.csr_matrix(
            (self.barycentric.reshape(-1), (rows, self.corner_vertices.reshape(-1))),
            shape=(self.n_points, self.n_target_vertices),
        )


@dataclass(frozen=True)
class Parametrization:
    """Both directions of §6.2.4 for one (SR, irregular template) pair.

    Attributes:
        sr_on_ir: SR vertices on irregular faces (evaluates irregular frames at SR vertices).
        ir_on_sr: irregular vertices on SR faces (evaluates SR values at irregular vertices).
        sr_distance: ``(n_sr,)`` distance of each SR vertex to the irregular surface at projection.
        ir_distance: ``(n_ir,)`` distance of each irregular vertex to the SR surface.
    """

    sr_on_ir: BarycentricMap
    ir_on_sr: BarycentricMap
    sr_distance: np.ndarray
    ir_distance: np.ndarray


def parametrize(
    sr_vertices: np.ndarray, sr_faces: np.ndarray, ir_vertices: np.ndarray, ir_faces: np.ndarray
) -> Parametrization:
    """Barycentric parametrization in both directions by closest-point projection (§6.2.4).

    The SR vertices are projected onto the irregular surface (``sr_on_ir``); the irregular
    vertices onto the SR surface *as given* (``ir_on_sr``). In the pipeline the SR vertices
    were projected before (§7.2 iii), so the SR surface lies on the irregular one.
    """
    to_ir = project_to_surface(sr_vertices, ir_vertices, ir_faces, source="irregular template")
    to_sr = project_to_surface(ir_vertices, sr_vertices, sr_faces, source="semi-regular mesh")
    return Parametrization(
        sr_on_ir=BarycentricMap.from_projection(to_ir, ir_faces, len(ir_vertices)),
        ir_on_sr=BarycentricMap.from_projection(to_sr, sr_faces, len(sr_vertices)),
        sr_distance=to_ir.distance,
        ir_distance=to_sr.distance,
    )


def transfer_to_frames(param: Parametrization | BarycentricMap, ir_frames: np.ndarray) -> np.ndarray:
    """SR meshes of all frames ``(T, n_sr, 3)`` from irregular frames ``(T, n_ir, 3)`` of one connectivity."""
    mapping = param.sr_on_ir if isinstance(param, Parametrization) else param
    return mapping.apply(ir_frames)


def sr_to_ir(param: Parametrization | BarycentricMap, sr_values: np.ndarray) -> np.ndarray:
    """Map SR vertex values ``(..., n_sr, d)`` back to the irregular mesh: ``(..., n_ir, d)``."""
    mapping = param.ir_on_sr if isinstance(param, Parametrization) else param
    return mapping.apply(sr_values)


def ir_to_sr(param: Parametrization | BarycentricMap, ir_values: np.ndarray) -> np.ndarray:
    """Irregular vertex values ``(..., n_ir, d)`` at the SR vertices: ``(..., n_sr, d)`` (same as transfer)."""
    return transfer_to_frames(param, ir_values)
