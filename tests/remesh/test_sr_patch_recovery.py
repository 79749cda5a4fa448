"""Recovering the patch table of an SR mesh made elsewhere (the authors' GALLOP SR meshes)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from meshae.errors import MeshDataError
from meshae.remesh.collection import patch_table_of_semiregular
from meshae.remesh.subdivide import subdivide


def _shuffled(sr, seed=0):
    """The SR mesh with its non-base vertices permuted and its faces shuffled: only connectivity left."""
    rng = np.random.default_rng(seed)
    n_base = int(sr.base_faces.max()) + 1  # subdivide() puts the base vertices first
    perm = np.concatenate([np.arange(n_base), n_base + rng.permutation(len(sr.vertices) - n_base)])
    new_of_old = np.argsort(perm)
    return new_of_old, new_of_old[sr.faces][rng.permutation(len(sr.faces))]


@pytest.mark.parametrize("level", [1, 3, 4])
def test_recovers_subdivides_own_table_from_a_shuffled_closed_mesh(level):
    ico = trimesh.creation.icosahedron()
    sr = subdivide(ico.vertices, ico.faces, level)
    new_of_old, faces = _shuffled(sr)
    table = patch_table_of_semiregular(faces, sr.base_faces, level)
    assert np.array_equal(table, new_of_old[sr.patch_vertices])


def test_recovers_an_open_mesh_and_either_base_orientation():
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0.0]]), np.array([[0, 1, 2], [0, 2, 3]])
    sr = subdivide(*square, 3)
    new_of_old, faces = _shuffled(sr, seed=1)
    table = patch_table_of_semiregular(faces, sr.base_faces[:, [0, 2, 1]], 3)  # base faces flipped
    assert np.array_equal(table, new_of_old[sr.patch_vertices])  # oriented as the SR faces


def test_a_wrong_level_or_base_mesh_is_refused():
    ico = trimesh.creation.icosahedron()
    sr = subdivide(ico.vertices, ico.faces, 2)
    with pytest.raises(MeshDataError, match="patches in the SR mesh, not one"):
        patch_table_of_semiregular(sr.faces, sr.base_faces, 3)
    with pytest.raises(MeshDataError, match="not one"):
        patch_table_of_semiregular(sr.faces, sr.base_faces[:, [0, 0, 1]], 2)


@pytest.mark.parametrize("animal, n_patches", [("horse", 115), ("camel", 100), ("elephant", 120)])
def test_the_authors_gallop_sr_meshes_are_their_base_mesh_subdivided_four_times(shared_data, animal, n_patches):
    from meshae.datasets.gallop import load_gallop_semiregular
    from meshae.datasets.readers import read_mesh

    sequence = load_gallop_semiregular(shared_data / "gallop", [animal])[0]
    table = patch_table_of_semiregular(sequence.faces, read_mesh(sequence.info["base_mesh"]).faces, 4)
    assert table.shape == (n_patches, 153)
    assert np.unique(table).size == sequence.n_vertices  # every SR vertex in some patch
