"""Base meshes with known corner degrees for the patch tests (subdivided to SR meshes there)."""

from __future__ import annotations

import numpy as np
import trimesh


def planar_grid(m: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """A flat patch of the regular triangular lattice: ``m × m`` vertices, interior degree 6, a boundary."""
    vertices = np.array([(x + 0.5 * y, y * np.sqrt(3) / 2, 0.0) for y in range(m) for x in range(m)])
    faces = []
    for y in range(m - 1):
        for x in range(m - 1):
            a = y * m + x
            faces += [(a, a + 1, a + m), (a + 1, a + m + 1, a + m)]
    return vertices, np.array(faces)


def double_cone(n: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Closed bipyramid: two apices of degree ``n``, an equator of degree 4."""
    ring = [(np.cos(2 * np.pi * k / n), np.sin(2 * np.pi * k / n), 0.0) for k in range(n)]
    vertices = np.array([(0.0, 0.0, 1.0), (0.0, 0.0, -1.0), *ring])
    faces = [(0, 2 + k, 2 + (k + 1) % n) for k in range(n)] + [(1, 2 + (k + 1) % n, 2 + k) for k in range(n)]
    return vertices, np.array(faces)


def icosahedron() -> tuple[np.ndarray, np.ndarray]:
    """Closed, every base vertex of degree 5."""
    ico = trimesh.creation.icosahedron()
    return np.asarray(ico.vertices), np.asarray(ico.faces)
