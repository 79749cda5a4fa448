"""Writers of small mesh files in every supported format, for the dataset tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def write_obj(path: Path, vertices: np.ndarray, polygons: list[list[int]] | np.ndarray) -> Path:
    lines = ["# test mesh"] + [f"v {x!r} {y!r} {z!r}" for x, y, z in np.asarray(vertices, dtype=float).tolist()]
    lines += ["f " + " ".join(str(int(i) + 1) for i in poly) for poly in polygons]
    path.write_text("\n".join(lines) + "\n")
    return path


def write_off(path: Path, vertices: np.ndarray, polygons: list[list[int]] | np.ndarray) -> Path:
    lines = ["OFF", f"{len(vertices)} {len(polygons)} 0"]
    lines += [f"{x!r} {y!r} {z!r}" for x, y, z in np.asarray(vertices, dtype=float).tolist()]
    lines += [f"{len(poly)} " + " ".join(str(int(i)) for i in poly) for poly in polygons]
    path.write_text("\n".join(lines) + "\n")
    return path


def write_ply_ascii(path: Path, vertices: np.ndarray, polygons: list[list[int]] | np.ndarray) -> Path:
    header = ["ply", "format ascii 1.0", f"element vertex {len(vertices)}", "property double x",
              "property double y", "property double z", f"element face {len(polygons)}",
              "property list uchar int vertex_indices", "end_header"]
    lines = header + [f"{x!r} {y!r} {z!r}" for x, y, z in np.asarray(vertices, dtype=float).tolist()]
    lines += [f"{len(poly)} " + " ".join(str(int(i)) for i in poly) for poly in polygons]
    path.write_text("\n".join(lines) + "\n")
    return path


def write_ply_binary(path: Path, vertices: np.ndarray, faces: np.ndarray) -> Path:
    import trimesh

    mesh = trimesh.Trimesh(np.asarray(vertices, dtype=float), np.asarray(faces), process=False)
    path.write_bytes(mesh.export(file_type="ply", encoding="binary"))
    return path


def write_stl(path: Path, vertices: np.ndarray, faces: np.ndarray) -> Path:
    import trimesh

    mesh = trimesh.Trimesh(np.asarray(vertices, dtype=float), np.asarray(faces), process=False)
    path.write_bytes(mesh.export(file_type="stl"))
    return path


def grid_mesh(nx: int = 4, ny: int = 3, seed: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A triangulated ``nx x ny`` grid; vertices numbered in order of first use by the faces."""
    x, y = np.meshgrid(np.arange(nx + 1, dtype=float), np.arange(ny + 1, dtype=float), indexing="ij")
    vertices = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], axis=1)
    if seed is not None:
        vertices[:, 2] = np.random.default_rng(seed).normal(size=x.size)
    idx = np.arange(x.size).reshape(nx + 1, ny + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    # Renumber vertices by first appearance so that STL (no shared vertices) merges back identically.
    order = np.unique(faces.ravel(), return_index=True)[1]
    first_use = faces.ravel()[np.sort(order)]
    rank = np.empty(len(vertices), dtype=np.int64)
    rank[first_use] = np.arange(len(first_use))
    return vertices[first_use], rank[faces]
