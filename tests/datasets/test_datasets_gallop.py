"""GALLOP loaders (§7.1.1): shared npz files, OBJ folders in Sumner's and CraGL's layouts, SR frames."""

from __future__ import annotations

import numpy as np
import pytest

from dataset_files import grid_mesh, write_obj
from meshae.datasets.gallop import (
    load_gallop, load_gallop_authors_reference_template, load_gallop_obj_folder, load_gallop_semiregular,
)
from meshae.errors import MeshDataError

SIZES = {"horse": 8431, "camel": 21887, "elephant": 42321}


@pytest.fixture(scope="module")
def gallop(shared_data):
    return {s.name: s for s in load_gallop(shared_data / "gallop")}


@pytest.mark.shared_data
def test_sizes_split_and_metadata(gallop):
    assert list(gallop) == ["horse", "camel", "elephant"]
    for name, n in SIZES.items():
        s = gallop[name]
        assert s.vertices.shape == (48, n, 3)
        assert s.split == ["train"] * 34 + ["test"] * 14  # round(0.7 * 48) = 34, §8.2.1
        assert s.attributes["frame_id"] == list(range(1, 49))
        assert s.info["derived"] is (name == "camel")
        assert ("derived" in s.source) is (name == "camel")


@pytest.mark.shared_data
def test_scale_to_sumner_reproduces_the_normalization_range(gallop):
    # SOURCES.md 1a: CraGL = Sumner x s; the global min/max of Sumner's sequence are norm_min/max.
    for name in ("horse", "elephant"):
        s = gallop[name]
        sumner = s.vertices.astype(np.float64) * s.info["scale_to_sumner"]
        np.testing.assert_allclose([sumner.min(), sumner.max()], [s.info["norm_min"], s.info["norm_max"]], rtol=1e-6)
    # The derived camel (rebuilt from SR frames) only approximates its range: within 2%.
    camel = gallop["camel"]
    assert camel.info["scale_to_sumner"] == 1.0
    np.testing.assert_allclose([camel.vertices.min(), camel.vertices.max()],
                               [camel.info["norm_min"], camel.info["norm_max"]], rtol=0.02)


@pytest.mark.shared_data
@pytest.mark.parametrize("animal,folder,file", [("horse", "horse-gallop", "0001.obj"), ("elephant", "elephant-gallop", "1.obj")])
def test_untouched_obj_original_equals_npz_frame_0(shared_data, gallop, tmp_path, animal, folder, file):
    sequence = load_gallop_obj_folder(shared_data / "gallop/irregular" / folder)  # CraGL layout, one frame
    assert sequence.name == animal and sequence.n_frames == 1
    np.testing.assert_array_equal(sequence.faces, gallop[animal].faces)
    assert np.abs(sequence.vertices[0] - gallop[animal].vertices[0]).max() < 1e-7  # float32 round trip


@pytest.mark.shared_data
def test_semiregular_frames_have_256_times_the_base_faces(shared_data):
    sequences = load_gallop_semiregular(shared_data / "gallop")
    assert [s.name for s in sequences] == ["horse_sr4", "camel_sr4", "elephant_sr4"]
    for s, (n_vertices, n_faces) in zip(sequences, [(14745, 29440), (12802, 25600), (15362, 30720)]):
        assert s.vertices.shape == (48, n_vertices, 3) and s.faces.shape == (n_faces, 3)
        assert s.faces.shape[0] == 256 * s.info["n_base_faces"]
        assert s.attributes["irregular_frame_id"] == list(range(1, 49))
        assert s.split.count("train") == 34  # §8.2.1: "34 training shapes"
        assert -1.0 - 1e-3 <= s.vertices.min() and s.vertices.max() <= 1.0 + 1e-3


@pytest.mark.shared_data
def test_derived_camel_is_the_authors_sr_camel_carried_back_in_the_files_frame(shared_data, gallop):
    """SOURCES.md 1d, checked: the camel's irregular frames, in the files' norm_min / norm_max frame,
    are the authors' SR frames carried through the reference pose's projection onto their SR
    template; a min-max normalization of the derived frames themselves scales them 0.88 % more."""
    from meshae.geometry.normalize import normalize_to_unit_cube
    from meshae.remesh.parametrize import parametrize, sr_to_ir
    from meshae.studies.remeshing import normalized_frames

    camel, root = gallop["camel"], shared_data / "gallop"
    theirs = load_gallop_semiregular(root, ["camel"])[0]
    reference, sr_template, sr_faces = load_gallop_authors_reference_template(root, theirs, camel.faces)
    back = parametrize(sr_template, sr_faces, reference, camel.faces)
    carried = sr_to_ir(back, theirs.vertices[::8].astype(np.float64))
    in_files_frame = normalized_frames(camel)[::8]
    assert np.abs(carried - in_files_frame).max() < 1e-5
    _, own = normalize_to_unit_cube(camel.vertices, keep_aspect=True, method="minmax")
    files_scale = 2.0 / (camel.info["norm_max"] - camel.info["norm_min"])
    assert float(own.scale) / files_scale == pytest.approx(1.0088, abs=2e-4)


def test_authors_reference_template_of_another_mesh_is_refused(tmp_path):
    from meshae.datasets.contract import MeshSequence

    vertices, faces = grid_mesh(3, 2)
    template = write_obj(tmp_path / "camel_proj2ref.obj", vertices, faces)
    frames = np.zeros((2, len(vertices) + 1, 3), dtype=np.float32)  # one vertex more than the template
    theirs = MeshSequence("camel_sr4", faces.astype(np.int32), frames, ["train", "test"],
                          info={"animal": "camel", "template_projected": str(template)})
    with pytest.raises(MeshDataError, match="SR template has 12 vertices, the camel SR frames 13"):
        load_gallop_authors_reference_template(tmp_path, theirs, faces)


def test_sumner_and_cragl_folders_are_ordered_by_frame_number(tmp_path):
    vertices, faces = grid_mesh(3, 2)
    sumner, cragl = tmp_path / "sumner", tmp_path / "cragl"
    sumner.mkdir(), cragl.mkdir()
    numbers = [10, 2, 1, 3, 11, 4, 5, 6, 7, 8]
    for n in numbers:
        write_obj(sumner / f"camel-gallop-{n:02d}.obj", vertices + n, faces)
        write_obj(cragl / f"{n}.obj", vertices + n, faces)
    write_obj(sumner / "camel-gallop-reference.obj", vertices, faces)
    a = load_gallop_obj_folder(sumner)
    b = load_gallop_obj_folder(cragl, name="camel")
    for s in (a, b):
        assert s.name == "camel"
        assert s.attributes["frame_id"] == sorted(numbers)
        np.testing.assert_array_equal(s.vertices[:, 0, 0], np.array(sorted(numbers), float) + vertices[0, 0])
        assert s.split == ["train"] * 7 + ["test"] * 3
    assert a.info["reference"].endswith("camel-gallop-reference.obj")
    write_obj(cragl / "5.obj", vertices[:-1], faces[:-2])
    with pytest.raises(MeshDataError, match=r"5\.obj"):
        load_gallop_obj_folder(cragl)


def test_missing_animal_says_where_it_looked(tmp_path):
    with pytest.raises(FileNotFoundError, match="horse_gallop.npz.*data/raw/gallop/horse"):
        load_gallop(tmp_path, animals=["horse"])
    with pytest.raises(ValueError, match="unknown GALLOP animals"):
        load_gallop(tmp_path, animals=["zebra"])


def test_load_gallop_falls_back_to_obj_folders(tmp_path):
    vertices, faces = grid_mesh(2, 2)
    (tmp_path / "camel").mkdir()
    for n in range(1, 11):
        write_obj(tmp_path / "camel" / f"camel-gallop-{n:02d}.obj", vertices * n, faces)
    (camel,) = load_gallop(tmp_path, animals=["camel"])
    assert camel.n_frames == 10 and camel.split.count("train") == 7 and camel.info["derived"] is False
    np.testing.assert_allclose(camel.vertices[4], vertices * 5)
