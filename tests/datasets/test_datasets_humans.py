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


def test_align_about_vertical_undoes_known_rotations():
    from meshae.datasets.humans import align_about_vertical

    vertices, _ = grid_mesh(4, 3, seed=2)
    angles = np.radians([0.0, 30.0, -100.0, 170.0])
    c, s = np.cos(angles)[:, None], np.sin(angles)[:, None]
    frames = np.repeat(vertices[None], 4, axis=0)
    # rotation about y through the centroid: z' = z c - x s, x' = z s + x c
    centred = frames - vertices.mean(0)
    rotated = centred.copy()
    rotated[..., 2] = centred[..., 2] * c - centred[..., 0] * s
    rotated[..., 0] = centred[..., 2] * s + centred[..., 0] * c
    rotated += vertices.mean(0) + np.array([[[0.0, 0.0, 0.0]], [[1.0, 2.0, 3.0]], [[0.0, 0.0, 0.0]], [[-4.0, 0.0, 1.0]]])
    aligned, found = align_about_vertical(rotated, 0, vertical_axis=1)
    np.testing.assert_allclose(np.degrees(found), [0.0, -30.0, 100.0, -170.0], atol=1e-9)
    np.testing.assert_allclose(aligned - aligned.mean(1, keepdims=True), np.repeat((vertices - vertices.mean(0))[None], 4, 0), atol=1e-9)
    np.testing.assert_allclose(aligned.mean(1), rotated.mean(1))  # centroids kept


def test_faust_alignment_is_applied_and_recorded(tmp_path):
    vertices, faces = grid_mesh(3, 3, seed=4)
    turned = vertices[:, [2, 1, 0]] * [1, 1, -1]  # 90 degrees about y (about the origin)
    for i in range(10):
        write_ply_binary(tmp_path / f"tr_reg_{i:03d}.ply", vertices if i % 2 == 0 else turned, faces)
    (s,) = load_faust(tmp_path)
    np.testing.assert_allclose(np.abs(s.attributes["facing_rotation_deg"]), [0.0, 90.0] * 5, atol=1e-4)
    centred = s.vertices - s.vertices.mean(1, keepdims=True)
    np.testing.assert_allclose(centred, np.repeat(centred[:1], 10, 0), atol=1e-5)
    (raw,) = load_faust(tmp_path, align_facing=False)
    assert raw.attributes["facing_rotation_deg"] == [0.0] * 10 and not raw.info["rotated_to_common_facing"]
