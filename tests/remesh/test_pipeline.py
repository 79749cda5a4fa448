"""The remeshing pipeline (§7.2): structure of the result, cache, save/load, sequences, bad input."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from meshae.datasets.contract import MeshSequence
from meshae.errors import MeshDataError
from meshae.remesh.pipeline import RemeshConfig, load_remeshing, remesh_mesh, remesh_sequence, save_remeshing
from meshae.remesh.subdivide import check_semiregular

TINY = {
    "name": "tiny-test",
    "pool_size": 20_000,
    "start_level": 2,
    "coarsen": {"target_faces": 20},
    "stages": {
        "chamfer": {"level": 2, "loss": "chamfer", "iterations": 30, "n_samples": 1000, "torch_threads": 1},
        "ot": {"level": 3, "loss": "ot", "iterations": 3, "ot_points": 150, "w_edge": 1e-4, "w_laplacian": 0.01, "torch_threads": 1},
    },
}


@pytest.fixture(scope="module")
def sphere_remeshing(tmp_path_factory):
    sphere = trimesh.creation.icosphere(3)
    vertices = sphere.vertices * np.array([1.0, 0.8, 0.6]) * 3.0 + 5.0  # an ellipsoid away from the origin
    cache = tmp_path_factory.mktemp("remesh-cache")
    return vertices, sphere.faces, cache, remesh_mesh(vertices, sphere.faces, TINY, cache_directory=cache)


def test_result_is_semi_regular_projected_and_parametrized(sphere_remeshing):
    vertices, faces, _, result = sphere_remeshing
    sr = result.sr
    assert sr.level == 3 and sr.n_base_faces <= 20 and sr.n_faces == sr.n_base_faces * 4**3
    assert check_semiregular(sr) == []
    interior = sr.vertex_level > 0
    valence = np.bincount(np.unique(np.sort(sr.faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), 1), axis=0).ravel())
    assert np.all(valence[interior] == 6)  # a closed surface: every subdivision vertex has valence 6
    # (iii) the SR vertices lie on the irregular surface, in the input's coordinates
    assert result.parametrization.sr_distance.max() < 1e-9
    assert np.abs(result.sr.vertices.mean(0) - vertices.mean(0)).max() < 0.2
    # the maps reproduce the SR mesh from the template and the template (closely) from the SR mesh
    assert np.allclose(result.transfer(vertices[None])[0], sr.vertices, atol=1e-9)
    back = result.parametrization.ir_on_sr.apply(sr.vertices)
    assert np.linalg.norm(back - vertices, axis=1).mean() < 0.02 * np.ptp(vertices, axis=0).max()
    assert set(result.timings) >= {"coarsen", "subdivide", "project", "parametrize"}
    assert {"fit_level2_chamfer", "fit_level3_ot"} == set(result.histories)


def test_cache_hit_and_save_load_round_trip(sphere_remeshing, tmp_path):
    vertices, faces, cache, result = sphere_remeshing
    again = remesh_mesh(vertices, faces, TINY, cache_directory=cache)  # from the cache: identical
    assert again.key == result.key and np.array_equal(again.sr.vertices, result.sr.vertices)
    changed = RemeshConfig.from_mapping({**TINY, "seed": 1})
    from meshae.remesh.pipeline import remeshing_key

    assert remeshing_key(vertices, faces, changed) != result.key
    path = save_remeshing(result, tmp_path / "sphere.npz")
    loaded = load_remeshing(path)
    for name in ("vertices", "faces", "patch_vertices", "face_base", "vertex_level", "base_faces"):
        assert np.array_equal(getattr(loaded.sr, name), getattr(result.sr, name))
    assert np.array_equal(loaded.parametrization.ir_on_sr.barycentric, result.parametrization.ir_on_sr.barycentric)
    assert np.array_equal(loaded.histories["fit_level2_chamfer"]["total"], result.histories["fit_level2_chamfer"]["total"])
    assert loaded.config == result.config
    with pytest.raises(MeshDataError, match="not a remeshing result"):
        np.savez(tmp_path / "other.npz", x=np.zeros(3))
        load_remeshing(tmp_path / "other.npz")


def test_sequence_remeshing_follows_a_rigid_motion():
    sphere = trimesh.creation.icosphere(3)
    angle = np.linspace(0, 1.0, 3)
    rotations = np.stack([[[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]] for a in angle])
    frames = np.einsum("tij,nj->tni", rotations, sphere.vertices) + np.array([0.0, 0.0, 2.0])
    sequence = MeshSequence("spinning", sphere.faces, frames, split=["train", "train", "test"])
    remeshed = remesh_sequence(sequence, TINY, use_cache=False)
    template = remeshed.frames[0]
    expected = np.einsum("tij,nj->tni", rotations, template - [0, 0, 2.0]) + [0, 0, 2.0]
    assert remeshed.frames.shape == (3, remeshed.result.sr.n_vertices, 3)
    assert np.abs(remeshed.frames - expected).max() < 1e-5  # float32 frames of the contract


def test_open_mesh_with_the_boundary_loss():
    cylinder = trimesh.creation.cylinder(radius=0.5, height=2.0, sections=24)
    keep = np.abs(cylinder.face_normals[:, 2]) < 0.5
    tube = trimesh.Trimesh(cylinder.vertices, cylinder.faces[keep], process=True)
    tube = tube.subdivide()
    config = {**TINY, "coarsen": {"target_faces": 16},
              "stages": {name: {**stage, "w_boundary": 1.0, "n_boundary_samples": 200} for name, stage in TINY["stages"].items()}}
    result = remesh_mesh(tube.vertices, tube.faces, config, use_cache=False)
    assert check_semiregular(result.sr) == []
    assert np.all(result.histories["fit_level2_chamfer"]["boundary"] > 0)
    z = result.sr.vertices[:, 2]
    assert z.max() - z.min() > 1.9  # the SR tube spans the irregular tube's height (2)


def test_bad_input_is_refused_with_a_reason():
    sphere = trimesh.creation.icosphere(2)
    broken = sphere.vertices.copy()
    broken[7] = np.nan
    with pytest.raises(MeshDataError, match="NaN"):
        remesh_mesh(broken, sphere.faces, TINY, source="broken.obj", use_cache=False)
    with pytest.raises(MeshDataError, match="below 4"):
        remesh_mesh(sphere.vertices, sphere.faces, {**TINY, "coarsen": {"target_faces": 2}}, use_cache=False)
    two = np.concatenate([sphere.faces, sphere.faces + len(sphere.vertices)])
    with pytest.raises(MeshDataError, match="connected components"):
        remesh_mesh(np.concatenate([sphere.vertices, sphere.vertices + 3]), two,
                    {**TINY, "coarsen": {"target_faces": 1}}, use_cache=False)
    with pytest.raises(MeshDataError, match="exceeds"):
        remesh_mesh(sphere.vertices, sphere.faces, {**TINY, "coarsen": {"target_faces": 10_000}}, use_cache=False)
    with pytest.raises(ValueError, match="unknown settings"):
        RemeshConfig.from_mapping({"coarsen": {"target_faces": 20, "lambda_e": 1.0}})


def test_target_below_what_the_topology_allows_errors_instead_of_hanging():
    # a closed torus needs more than a handful of faces; the coarsener must stop and say so
    torus = trimesh.creation.torus(major_radius=1.0, minor_radius=0.3, major_sections=24, minor_sections=12)
    with pytest.raises(ValueError):
        remesh_mesh(torus.vertices, torus.faces, {**TINY, "coarsen": {"target_faces": 4}}, use_cache=False)


@pytest.mark.slow
def test_gallop_horse_with_few_iterations(shared_data):
    data = np.load(shared_data / "gallop" / "irregular" / "horse_gallop.npz")
    config = {**TINY, "start_level": 3, "coarsen": {"target_faces": 115},
              "stages": {"chamfer": {**TINY["stages"]["chamfer"], "level": 3, "iterations": 10},
                         "ot": {**TINY["stages"]["ot"], "level": 4, "iterations": 2}}}
    result = remesh_mesh(data["vertices"][0], data["faces"], config, source="horse", use_cache=False)
    sr = result.sr
    assert 100 <= sr.n_base_faces <= 115 and sr.n_faces == sr.n_base_faces * 256
    assert check_semiregular(sr) == []
    assert result.parametrization.sr_distance.max() < 1e-9
    assert result.parametrization.ir_on_sr.n_points == 8431


def test_two_components_duplicate_vertices_and_degenerate_faces_are_remeshed():
    sphere = trimesh.creation.icosphere(3)
    n = len(sphere.vertices)
    vertices = np.concatenate([sphere.vertices, sphere.vertices + [3.0, 0, 0], sphere.vertices[:1]])
    faces = np.concatenate([sphere.faces, sphere.faces + n])
    faces[faces == 0] = 2 * n  # vertex 0 replaced by a duplicate at the same position
    faces = np.concatenate([faces, [[1, 1, 2]]])  # and a degenerate face
    result = remesh_mesh(vertices, faces, {**TINY, "coarsen": {"target_faces": 40}}, use_cache=False)
    assert check_semiregular(result.sr) == []
    from meshae.geometry.topology import connected_components

    assert connected_components(result.sr.faces, result.sr.n_vertices)[0] == 2  # both spheres kept
    assert result.parametrization.sr_distance.max() < 1e-9


def test_table_7_1_errors_are_rigid_invariant_and_zero_for_the_mesh_itself(sphere_remeshing):
    from meshae.studies.remeshing import reference_sr_errors, remeshing_errors, summarize_errors, table_7_1

    vertices, faces, _, result = sphere_remeshing
    angle = np.linspace(0.0, 1.5, 4)
    rotations = np.stack([[[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]] for a in angle])
    frames = np.einsum("tij,nj->tni", rotations, vertices) + np.arange(4)[:, None, None]
    ours = remeshing_errors(frames, faces, result.sr.faces, result.parametrization, shape="ellipsoid")
    # RecErr (sum of squared distances) of remeshing twice: the template's projection error in every frame
    expected = (result.parametrization.ir_distance**2).sum()
    assert np.allclose(ours.errors, expected, rtol=1e-9) and ours.errors[0] > 0
    assert np.allclose(ours.hausdorff, ours.hausdorff[0], rtol=1e-6)
    itself = reference_sr_errors(frames, faces, frames, faces, shape="ellipsoid")  # SR = IR: no error
    assert itself.errors.max() < 1e-20 and itself.hausdorff.max() < 1e-9
    summary = summarize_errors(ours)
    assert summary["hausdorff_x_vertices"] == pytest.approx(ours.hausdorff.mean() * len(vertices))
    table = table_7_1([summary, summarize_errors(itself)])
    assert table.loc["ellipsoid", "frames"] == 4 and table.loc["ellipsoid", "error (thesis)"] == "–"


def test_gallop_reference_pose_is_a_template_of_the_sequence(shared_data):
    from meshae.datasets.gallop import load_gallop_reference_pose as gallop_reference_pose

    data = np.load(shared_data / "gallop" / "irregular" / "horse_gallop.npz")
    reference = gallop_reference_pose(shared_data / "gallop", "horse", data["faces"])
    assert reference.shape == (8431, 3)
    with pytest.raises(MeshDataError, match="does not share"):
        gallop_reference_pose(shared_data / "gallop", "horse", data["faces"][::-1])


def test_stages_may_share_a_level_and_levels_must_rise_by_at_most_one():
    stages = {**TINY["stages"], "polish": {"level": 3, "loss": "chamfer", "iterations": 5, "n_samples": 500,
                                           "ir_samples": "vertices", "torch_threads": 1}}
    config = RemeshConfig.from_mapping({**TINY, "stages": stages})
    assert config.levels == (2, 3, 3) and config.final_level == 3
    assert [stage.loss for stage in config.stages] == ["chamfer", "ot", "chamfer"]
    assert RemeshConfig.from_mapping(config.to_dict()) == config
    assert RemeshConfig.from_mapping(TINY).stage_levels is None  # consecutive levels keep the old identity
    with pytest.raises(ValueError, match="rising by 0 or 1"):
        RemeshConfig.from_mapping({**TINY, "stages": {**TINY["stages"], "ot": {**TINY["stages"]["ot"], "level": 4}}})
    with pytest.raises(ValueError, match="every stage a level"):
        RemeshConfig.from_mapping({**TINY, "stages": {**stages, "polish": {"loss": "chamfer"}}})
    sphere = trimesh.creation.icosphere(3)
    result = remesh_mesh(sphere.vertices, sphere.faces, config, use_cache=False)
    assert result.sr.level == 3 and check_semiregular(result.sr) == []
    assert set(result.histories) == {"fit_level2_chamfer", "fit_level3_ot", "fit_level3_chamfer"}
    assert len(result.histories["fit_level3_chamfer"]["total"]) == 5


def test_stage_guard_undoes_a_stage_that_moves_the_mesh_away_from_the_input():
    """A second stage that only shrinks the mesh (a stiff edge term and no distance pull worth
    the name) is undone by the stage guard; without the guard it stays and the error grows."""
    sphere = trimesh.creation.icosphere(3)
    shrink = {"level": 2, "loss": "chamfer", "iterations": 40, "n_samples": 200, "w_edge": 50.0, "lr": 0.5,
              "torch_threads": 1}
    stages = {"chamfer": TINY["stages"]["chamfer"], "shrink": shrink}
    errors = {}
    for guard in (True, False):
        config = {**TINY, "stages": stages, "stage_guard": guard, "unfitted_guard": False}
        result = remesh_mesh(sphere.vertices, sphere.faces, config, use_cache=False)
        projection = trimesh.proximity.closest_point(trimesh.Trimesh(result.sr.vertices, result.sr.faces, process=False),
                                                     sphere.vertices)
        errors[guard] = float((projection[1] ** 2).sum())
        if guard:
            record = result.diagnostics["stage_guard"]["fit_level2_chamfer_2"]
            assert record["parts_undone"] == [0] and record["sum_sq_fitted"][0] > record["sum_sq_start"][0]
    assert errors[True] < errors[False] / 3


def test_table_7_1_jobs_write_errors_a_picture_and_the_table(tmp_path):
    """The Snakemake job bodies of Table 7.1 (remesh -> per-shape errors -> table) on a small
    BEAMS component with the tiny config."""
    import json

    from meshae.run.remesh_jobs import remesh_shape_job, shape_errors_job, table_7_1_job

    params = {"n_simulations": 2, "n_timesteps": 3, "seed": 0, "components": ["channel"]}
    config = {**TINY, "coarsen": {"target_faces": 18},
              "stages": {name: {**stage, "w_boundary": 1.0, "n_boundary_samples": 200} for name, stage in TINY["stages"].items()}}
    npz, errors = tmp_path / "channel.npz", tmp_path / "errors" / "channel.json"
    errors.parent.mkdir()
    remesh_shape_job("beams", "channel", config, npz, dataset_params=params)
    shape_errors_job("beams", "channel", npz, errors, dataset_params=params)
    payload = json.loads(errors.read_text())
    assert payload["ours"]["n_frames"] == 6 and np.isfinite(payload["ours"]["error_mean"])
    assert errors.with_suffix(".png").stat().st_size > 0
    table_7_1_job([errors], tmp_path / "tables")
    assert "channel" in (tmp_path / "tables" / "table_7_1.md").read_text()
