"""Geodesic distances on a mesh by the heat method (§2.2.2), through potpourri3d.

:class:`GeodesicSolver` prefactors the heat-method operators once and then answers
single-source, multi-source, pairwise and (small meshes) all-pairs queries.

Method, in order of preference:

* ``"mesh"``: ``potpourri3d.MeshHeatMethodDistanceSolver`` with ``use_robust=True``, i.e. the
  heat method on the intrinsic Delaunay "tufted cover" [SC20], which also works on
  non-manifold meshes and meshes with degenerate faces (the GALLOP camel, the semi-regular
  frames).
* ``"point_cloud"``: if potpourri3d refuses the mesh, and ``fallback=True``, its
  ``PointCloudHeatSolver`` on the vertex positions (ignores the connectivity, so distances
  may shortcut between close surface parts; :attr:`GeodesicSolver.method` says which ran).
  With ``fallback=False`` a :class:`MeshDataError` names the fault.

Vertices that are not in the same connected component as any source (including
unreferenced vertices) get distance ``inf``: the heat method itself returns meaningless
finite numbers there.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from meshae.errors import MeshDataError
from meshae.geometry import topology
from meshae.geometry.laplacian import as_vertices_faces

__all__ = ["GeodesicSolver", "ALL_PAIRS_LIMIT"]

ALL_PAIRS_LIMIT = 5000  # all_pairs() refuses larger meshes (n^2 floats, n solves)


class GeodesicSolver:
    """Heat-method geodesic distances (§2.2.2) on one mesh.

    >>> solver = GeodesicSolver(vertices, faces)
    >>> d = solver.distance(0)            # (n,)
    >>> D = solver.pairwise([0, 5, 9])     # (3, n)
    """

    def __init__(self, vertices: Any, faces: np.ndarray | None = None, t_coef: float = 1.0, fallback: bool = True):
        import potpourri3d as pp3d

        self.vertices, self.faces = as_vertices_faces(vertices, faces)
        self.n_vertices = self.vertices.shape[0]
        _, self._component, _ = topology.connected_components(self.faces, self.n_vertices)
        try:
            self._solver = pp3d.MeshHeatMethodDistanceSolver(
                np.ascontiguousarray(self.vertices), np.ascontiguousarray(self.faces), t_coef=t_coef, use_robust=True
            )
            self.method = "mesh"
        except (RuntimeError, ValueError) as error:
            if not fallback:
                raise MeshDataError(f"potpourri3d's heat method cannot handle this mesh: {error}") from error
            self._solver = pp3d.PointCloudHeatSolver(np.ascontiguousarray(self.vertices), t_coef=t_coef)
            self._component = np.zeros(self.n_vertices, dtype=np.int64)  # one cloud, all reachable
            self.method = "point_cloud"

    def _check_sources(self, sources: Sequence[int] | np.ndarray) -> np.ndarray:
        sources = np.atleast_1d(np.asarray(sources))
        if sources.size == 0:
            raise ValueError("no source vertex given")
        if not np.issubdtype(sources.dtype, np.integer):
            raise ValueError(f"source vertices must be integer indices, got dtype {sources.dtype}")
        bad = sources[(sources < 0) | (sources >= self.n_vertices)]
        if bad.size:
            raise IndexError(f"source vertex {int(bad[0])} out of range for {self.n_vertices} vertices")
        if self.method == "mesh" and np.any(self._component[sources] < 0):
            raise ValueError(f"source vertex {int(sources[self._component[sources] < 0][0])} is in no face")
        return sources.astype(np.int64)

    def _mask_unreachable(self, distance: np.ndarray, sources: np.ndarray) -> np.ndarray:
        reachable = np.isin(self._component, self._component[sources])
        return np.where(reachable, distance, np.inf)

    def distance(self, source: int | Sequence[int]) -> np.ndarray:
        """``(n,)`` distance to the nearest of one or several source vertices."""
        sources = self._check_sources(source)
        if sources.size == 1:
            result = self._solver.compute_distance(int(sources[0]))
        else:
            result = self._solver.compute_distance_multisource(sources.tolist())
        return self._mask_unreachable(np.asarray(result, dtype=np.float64), sources)

    def pairwise(self, sources: Sequence[int] | np.ndarray) -> np.ndarray:
        """``(len(sources), n)``: row i holds the distances from ``sources[i]``.

        One prefactored back-substitution per source (a loop over sources, not vertices).
        """
        sources = self._check_sources(sources)
        rows = np.empty((sources.size, self.n_vertices))
        for row, source in enumerate(sources.tolist()):
            rows[row] = self._solver.compute_distance(source)
        reachable = self._component[None, :] == self._component[sources][:, None]
        return np.where(reachable, rows, np.inf)

    def all_pairs(self, symmetrize: bool = True) -> np.ndarray:
        """``(n, n)`` distances between all vertices (meshes up to ``ALL_PAIRS_LIMIT`` vertices).

        The heat method is not exactly symmetric; with ``symmetrize`` the mean of D and D^T
        is returned.
        """
        limit = ALL_PAIRS_LIMIT
        if self.n_vertices > limit:
            raise ValueError(
                f"all-pairs geodesics on {self.n_vertices} vertices would need {self.n_vertices} solves and "
                f"{self.n_vertices ** 2 * 8 / 2**30:.1f} GiB; use pairwise() on a subset (limit {limit})"
            )
        distances = self.pairwise(np.arange(self.n_vertices))
        return 0.5 * (distances + distances.T) if symmetrize else distances
