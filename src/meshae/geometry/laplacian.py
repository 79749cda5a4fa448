"""Laplace operators of a mesh (§2.3.1), all as ``scipy.sparse`` matrices.

Sign convention: every L returned here is positive semi-definite (``f^T L f >= 0``), so the
spectrum starts at 0 (eq. 2.7 solves ``L phi = lambda M phi`` with ``lambda >= 0``).

* ``"robust"``: the cotan Laplace-Beltrami operator of the intrinsic Delaunay "tufted cover"
  [SC20] through ``robust_laplacian.mesh_laplacian``; handles non-manifold meshes, zero-area
  and sliver faces. ``M`` is its lumped (diagonal) mass matrix.
* ``"cotan"``: the plain cotan operator ``-igl.cotmatrix`` with the Voronoi-hybrid mass
  matrix ``igl.massmatrix``; undefined on degenerate faces (use ``"robust"`` there).
* ``"combinatorial"``: ``L_C = D - A`` (graph Laplacian), ``M = I``.
* ``"normalized"``: ``L_N = I - D^{-1/2} A D^{-1/2}``, ``M = I``; eigenvalues in [0, 2].
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp

from meshae.errors import MeshDataError
from meshae.geometry import topology
from meshae.geometry.mesh import Mesh, validate_arrays

__all__ = [
    "LAPLACIAN_KINDS",
    "laplacian",
    "combinatorial_laplacian",
    "normalized_laplacian",
    "as_vertices_faces",
]

LAPLACIAN_KINDS = ("robust", "cotan", "combinatorial", "normalized")


def as_vertices_faces(mesh_or_vertices: Any, faces: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Accept a :class:`Mesh`, a ``(V, F)`` pair, or ``vertices`` plus ``faces=``; validated."""
    if isinstance(mesh_or_vertices, Mesh):
        if faces is not None:
            raise ValueError("pass either a Mesh or vertices and faces, not both")
        return mesh_or_vertices.vertices, mesh_or_vertices.faces
    if faces is None:
        if isinstance(mesh_or_vertices, (tuple, list)) and len(mesh_or_vertices) == 2:
            mesh_or_vertices, faces = mesh_or_vertices
        else:
            raise ValueError("faces are required: pass a Mesh, a (vertices, faces) pair, or faces=")
    vertices, faces = validate_arrays(mesh_or_vertices, faces)
    if vertices.ndim != 2:
        raise MeshDataError(f"one mesh (n, 3) expected, got vertices of shape {vertices.shape}")
    return vertices, faces


def combinatorial_laplacian(faces: np.ndarray, n_vertices: int) -> sp.csr_matrix:
    """``L_C = D - A`` with the edge adjacency A and degree matrix D (§2.3.1)."""
    adjacency = topology.adjacency_matrix(faces, n_vertices)
    degree = sp.diags(topology.valences(adjacency).astype(np.float64))
    return (degree - adjacency).tocsr()


def normalized_laplacian(faces: np.ndarray, n_vertices: int) -> sp.csr_matrix:
    """``L_N = I - D^{-1/2} A D^{-1/2}`` (§2.3.1); rows of isolated vertices are zero."""
    adjacency = topology.adjacency_matrix(faces, n_vertices)
    degree = topology.valences(adjacency).astype(np.float64)
    inv_sqrt = np.zeros_like(degree)
    inv_sqrt[degree > 0] = 1.0 / np.sqrt(degree[degree > 0])
    scaling = sp.diags(inv_sqrt)
    identity = sp.diags((degree > 0).astype(np.float64))
    return (identity - scaling @ adjacency @ scaling).tocsr()


def laplacian(
    mesh_or_vertices: Any,
    faces: np.ndarray | None = None,
    kind: str = "robust",
    mollify_factor: float = 1e-5,
) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """Laplacian ``L`` and mass matrix ``M`` (both ``(n, n)`` CSR) of the chosen ``kind``.

    ``M`` is the identity for the graph Laplacians. ``mollify_factor`` is the intrinsic
    mollification of [SC20] for ``"robust"``.
    """
    vertices, faces = as_vertices_faces(mesh_or_vertices, faces)
    n = vertices.shape[0]
    if kind == "robust":
        import robust_laplacian

        stiffness, mass = robust_laplacian.mesh_laplacian(
            np.ascontiguousarray(vertices), np.ascontiguousarray(faces), mollify_factor=mollify_factor
        )
    elif kind == "cotan":
        import igl

        stiffness = -igl.cotmatrix(vertices, faces)
        mass = igl.massmatrix(vertices, faces, igl.MASSMATRIX_TYPE_VORONOI)
        if not np.isfinite(stiffness.data).all() or not np.isfinite(mass.data).all():
            raise MeshDataError(
                "cotan Laplacian has non-finite entries (degenerate faces?): use kind='robust'"
            )
    elif kind == "combinatorial":
        stiffness, mass = combinatorial_laplacian(faces, n), sp.identity(n, format="csr")
    elif kind == "normalized":
        stiffness, mass = normalized_laplacian(faces, n), sp.identity(n, format="csr")
    else:
        raise ValueError(f"unknown Laplacian kind {kind!r}: use one of {LAPLACIAN_KINDS}")
    return sp.csr_matrix(stiffness, dtype=np.float64), sp.csr_matrix(mass, dtype=np.float64)
