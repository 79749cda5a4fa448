"""Small mesh collections built inline for the spine tests."""

from __future__ import annotations

import numpy as np

from meshae.datasets.contract import MeshSequence


def grid_faces(rows: int, cols: int) -> np.ndarray:
    """Triangles of a rows x cols vertex grid."""
    index = np.arange(rows * cols).reshape(rows, cols)
    a, b = index[:-1, :-1].ravel(), index[:-1, 1:].ravel()
    c, d = index[1:, :-1].ravel(), index[1:, 1:].ravel()
    return np.concatenate([np.stack([a, b, c], 1), np.stack([b, d, c], 1)])


def low_rank_sequence(name: str, n_frames: int = 30, rows: int = 4, cols: int = 5, rank: int = 3,
                      n_test: int = 6, seed: int = 0) -> MeshSequence:
    """Frames = mean grid + ``rank`` fixed deformation modes with random coefficients."""
    rng = np.random.default_rng(seed)
    u, v = np.meshgrid(np.linspace(0, 1, cols), np.linspace(0, 1, rows))
    base = np.stack([u.ravel(), v.ravel(), np.zeros(u.size)], 1)
    modes = rng.normal(size=(rank, rows * cols, 3))
    coefficients = rng.normal(size=(n_frames, rank)) * 0.1
    vertices = base + np.einsum("tr,rnk->tnk", coefficients, modes)
    split = ["train"] * (n_frames - n_test) + ["test"] * n_test
    return MeshSequence(name=name, faces=grid_faces(rows, cols), vertices=vertices, split=split,
                        attributes={"step": list(range(n_frames))})
