"""load_folder: grouping by connectivity across OBJ/OFF/PLY/STL, sequence subfolders, splits."""

from __future__ import annotations

import numpy as np
import pytest

from dataset_files import grid_mesh, write_obj, write_off, write_ply_ascii, write_ply_binary, write_stl
from meshae.datasets.folder import load_folder, natural_key, temporal_split
from meshae.errors import MeshDataError


def test_natural_order_and_temporal_split():
    names = ["f10.obj", "f2.obj", "f1.obj", "F3.obj"]
    assert sorted(names, key=natural_key) == ["f1.obj", "f2.obj", "F3.obj", "f10.obj"]
    assert temporal_split(30, 0.7).count("train") == 21
    assert temporal_split(48, 0.7).count("train") == 33


def test_flat_folder_groups_by_connectivity_across_formats(tmp_path):
    grid_v, grid_f = grid_mesh(3, 2)
    # a quad mesh: the same grid written as quads must split into the grid's triangles
    quad_v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [2, 1, 0]], float)
    quads = [[0, 1, 2, 3], [1, 4, 5, 2]]
    write_obj(tmp_path / "grid_01.obj", grid_v, grid_f)
    write_off(tmp_path / "grid_02.off", grid_v + 1, grid_f)
    write_stl(tmp_path / "grid_03.stl", grid_v + 2, grid_f)
    write_ply_binary(tmp_path / "grid_10.ply", grid_v + 3, grid_f)
    write_ply_ascii(tmp_path / "quads_1.ply", quad_v, quads)
    write_obj(tmp_path / "quads_2.obj", quad_v * 2, quads)
    (tmp_path / "notes.txt").write_text("not a mesh")
    grid, quad = load_folder(tmp_path)
    assert (grid.name, quad.name) == ("grid", "quads")
    assert grid.frame_labels == ["grid_01", "grid_02", "grid_03", "grid_10"]
    expected = grid_v[None] + np.arange(4)[:, None, None]
    np.testing.assert_allclose(grid.vertices, expected, atol=1e-6)
    np.testing.assert_array_equal(grid.faces, grid_f)
    assert quad.faces.tolist() == [[0, 1, 2], [2, 3, 0], [1, 4, 5], [5, 2, 1]]
    np.testing.assert_allclose(quad.vertices[1], quad_v * 2)
    assert grid.split == ["train"] * 4


def test_sequence_subfolders_and_splits(tmp_path):
    v, f = grid_mesh(2, 2)
    for name, n in (("run_b", 10), ("run_a", 5)):
        (tmp_path / name).mkdir()
        for t in range(n):
            write_obj(tmp_path / name / f"{t}.obj", v + t, f)
    a, b = load_folder(tmp_path, split="last_fraction", fraction=0.3)
    assert (a.name, a.n_frames, b.name, b.n_frames) == ("run_a", 5, "run_b", 10)
    assert b.split == ["train"] * 7 + ["test"] * 3
    assert a.split == ["train"] * 3 + ["test"] * 2  # int(0.7 * 5) = 3
    np.testing.assert_allclose(b.vertices[:, 0, 0], np.arange(10) + v[0, 0])
    r1 = load_folder(tmp_path, split="random", fraction=0.3, seed=4)
    r2 = load_folder(tmp_path, split="random", fraction=0.3, seed=4)
    assert [s.split for s in r1] == [s.split for s in r2]
    assert r1[1].split.count("test") == 3
    assert any(load_folder(tmp_path, split="random", fraction=0.3, seed=k)[1].split != r1[1].split for k in range(5, 9))
    with pytest.raises(ValueError, match="unknown split"):
        load_folder(tmp_path, split="sometimes")
    write_obj(tmp_path / "run_a" / "3.obj", np.vstack([v, [[5.0, 5.0, 5.0]]]), f)
    with pytest.raises(MeshDataError, match=r"run_a/3\.obj: frame has 10 vertices"):
        load_folder(tmp_path)


def test_empty_or_missing_folder(tmp_path):
    with pytest.raises(MeshDataError, match="no mesh files"):
        load_folder(tmp_path)
    with pytest.raises(FileNotFoundError):
        load_folder(tmp_path / "missing")
    (tmp_path / "bad.obj").write_text("")
    with pytest.raises(MeshDataError, match=r"bad\.obj: file is empty"):
        load_folder(tmp_path)
