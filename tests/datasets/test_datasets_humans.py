"""FAUST and SCAPE loaders (§7.1.2), on small PLY files written by the tests (no FAUST data shipped)."""

from __future__ import annotations

import numpy as np
import pytest

from dataset_files import grid_mesh, write_ply_binary
from meshae.datasets.humans import load_faust, load_scape
from meshae.errors import MeshDataError


@pytest.fixture(scope="module")
def faust_root(tmp_path_factory):
    root = tmp_path_factory.mktemp("faust")
    folder = root / "training" / "registrations"  # FAUST's own layout
    folder.mkdir(parents=True)
    vertices, faces = grid_mesh(2, 2)
    for i in range(100):
        write_ply_binary(folder / f"tr_reg_{i:03d}.ply", vertices + [i, 0, 0], faces)
    return root


def test_faust_unknown_individuals(faust_root):
    (s,) = load_faust(faust_root, protocol="unknown_individuals")
    assert s.name == "faust" and s.n_frames == 100
    subject, pose = np.array(s.attributes["subject"]), np.array(s.attributes["pose"])
    np.testing.assert_array_equal(subject, np.arange(100) // 10)
    np.testing.assert_array_equal(pose, np.arange(100) % 10)
    test = np.array(s.split) == "test"
    assert (test.sum(), (~test).sum()) == (20, 80)
    assert set(subject[test]) == {8, 9} and not set(subject[~test]) & {8, 9}
    np.testing.assert_allclose(s.vertices[:, 0, 0] - s.vertices[0, 0, 0], np.arange(100))  # file order


def test_faust_unknown_poses(faust_root):
    (s,) = load_faust(faust_root, protocol="unknown_poses", test_poses=[1, 6])
    test = np.array(s.split) == "test"
    pose, subject = np.array(s.attributes["pose"]), np.array(s.attributes["subject"])
    assert (test.sum(), (~test).sum()) == (20, 80)
    assert set(pose[test]) == {1, 6}
    assert all((subject[test] == k).sum() == 2 for k in range(10))  # two poses of every individual


def test_faust_errors(faust_root, tmp_path):
    with pytest.raises(ValueError, match="unknown FAUST protocol"):
        load_faust(faust_root, protocol="sometimes")
    with pytest.raises(FileNotFoundError, match="data/raw/faust"):
        load_faust(tmp_path)
    vertices, faces = grid_mesh(2, 2)
    for i in range(3):
        write_ply_binary(tmp_path / f"tr_reg_{i:03d}.ply", vertices, faces if i != 2 else faces[::-1])
    with pytest.raises(MeshDataError, match=r"tr_reg_002\.ply: frame connectivity differs"):
        load_faust(tmp_path)


def test_scape_71_meshes_10_test(tmp_path):
    folder = tmp_path / "meshes"
    folder.mkdir()
    vertices, faces = grid_mesh(3, 1)
    for i in range(71):
        write_ply_binary(folder / f"mesh{i:03d}.ply", vertices * (1 + i / 100), faces)
    (s,) = load_scape(tmp_path)
    assert s.name == "scape" and s.n_frames == 71
    assert s.split.count("test") == 10
    assert s.attributes["mesh_id"] == list(range(71))
    (again,) = load_scape(tmp_path, seed=0)
    assert again.split == s.split
    assert load_scape(tmp_path, seed=1)[0].split != s.split
    with pytest.raises(FileNotFoundError, match="data/raw/scape"):
        load_scape(tmp_path / "nowhere")
