"""BEAMS, the generated TRUCK stand-in: meshes, boundaries, time behaviour, patterns, split."""

from __future__ import annotations

import numpy as np
import pytest

from meshae.datasets.beams import COMPONENTS, beam_mesh, make_beams
from meshae.geometry.topology import boundary_loops, nonmanifold_edges


@pytest.fixture(scope="module")
def beams():
    return make_beams()  # its generation time: benchmarks/bench_datasets.py


def _end_ring(component):
    p = len(beam_mesh(component)[1]) // (component.n_along + 1)
    return np.arange(component.n_along * p, (component.n_along + 1) * p), np.arange(p)


def test_default_size(beams):
    sequences = beams
    assert [s.name for s in sequences] == [c.name for c in COMPONENTS]
    counts = [s.n_vertices for s in sequences]
    assert all(500 <= n <= 3000 for n in counts) and len(set(counts)) == len(counts)
    assert len({s.faces.shape[0] for s in sequences}) == len(sequences)
    for s in sequences:
        assert s.n_frames == 32 * 30


def test_open_boundaries_and_manifold(beams):
    for s, component in zip(beams, COMPONENTS):
        loops = boundary_loops(s.faces)
        assert len(nonmanifold_edges(s.faces)) == 0
        # closed tubes: the two open ends; open profiles: one loop around the whole sheet
        assert len(loops) == (2 if component.closed else 1)


def test_first_timestep_is_the_rest_shape_and_fixed_end_never_moves(beams):
    for s, component in zip(beams, COMPONENTS):
        timestep = np.array(s.attributes["timestep"])
        rest = s.vertices[0]
        np.testing.assert_allclose(s.vertices[timestep == 0], np.broadcast_to(rest, (32,) + rest.shape), atol=1e-6)
        _, first_ring = _end_ring(component)
        np.testing.assert_allclose(s.vertices[:, first_ring], np.broadcast_to(rest[first_ring], (s.n_frames, len(first_ring), 3)), atol=1e-6)


def test_deformation_grows_smoothly_with_time(beams):
    for s in beams:
        frames = s.vertices.reshape(32, 30, s.n_vertices, 3).astype(np.float64)
        displacement = np.linalg.norm(frames - frames[:, :1], axis=-1).mean(-1)  # (sims, T)
        assert np.all(np.diff(displacement, axis=1) > 0)
        # smooth: no step larger than three times the average step
        steps = np.diff(displacement, axis=1)
        assert np.all(steps.max(1) < 3 * steps.mean(1))


def test_crush_displacement_of_the_impacted_end(beams):
    for s, component in zip(beams, COMPONENTS):
        ring, _ = _end_ring(component)
        pattern = np.array(s.attributes["pattern"])
        crush = np.array(s.attributes["crush"])
        shortening = s.vertices[0, ring, 0].mean() - s.vertices[:, ring, 0].mean(1)
        axial = pattern == 0  # pattern 0 crushes the end exactly by u(t)
        np.testing.assert_allclose(shortening[axial], crush[axial], atol=2e-5)
        # pattern 1: rigid rotation about the hinge; the end is crushed by u_max at the last step
        bent = shortening[~axial].reshape(-1, 30)
        assert np.all(np.diff(bent, axis=1) > 0)
        np.testing.assert_allclose(bent[:, -1], crush[~axial].reshape(-1, 30)[:, -1], rtol=0.1)


def test_two_patterns_separate_by_lateral_end_displacement(beams):
    for s, component in zip(beams, COMPONENTS):
        ring, _ = _end_ring(component)
        pattern = np.array(s.attributes["pattern"])
        last = np.array(s.attributes["timestep"]) == 29
        rest_centre = s.vertices[0, ring].mean(0)
        centre = s.vertices[last][:, ring].mean(1) - rest_centre
        lateral, shortening = np.abs(centre[:, 1]), -centre[:, 0]
        ratio = lateral / shortening
        assert set(pattern[last]) == {0, 1} and (pattern[last] == 0).sum() == 16
        assert ratio[pattern[last] == 0].max() < 0.01
        assert ratio[pattern[last] == 1].min() > 1.0
        sims = np.array(s.attributes["simulation"])[last]
        eccentricity = np.array(s.info["simulations"]["eccentricity"])[sims]
        np.testing.assert_array_equal(pattern[last], eccentricity >= 0.5)  # caused by a parameter


def test_truck_like_split(beams):
    s = beams[0]
    sim, t = np.array(s.attributes["simulation"]), np.array(s.attributes["timestep"])
    test = np.array(s.split) == "test"
    test_sims = s.info["test_simulations"]
    assert len(test_sims) == 2
    assert sorted(np.array(s.info["simulations"]["pattern"])[test_sims].tolist()) == [0, 1]
    assert np.all(test[np.isin(sim, test_sims)])
    assert np.all(test[t >= 21]) and not np.any(test[(t < 21) & ~np.isin(sim, test_sims)])
    assert test.sum() == 32 * 9 + 2 * 21
    assert all(seq.split == s.split for seq in beams)


def test_deterministic_by_seed():
    a = make_beams(n_simulations=4, n_timesteps=6, seed=5, components=["crash_box_left"])[0]
    b = make_beams(n_simulations=4, n_timesteps=6, seed=5, components=["crash_box_left"])[0]
    c = make_beams(n_simulations=4, n_timesteps=6, seed=6, components=["crash_box_left"])[0]
    np.testing.assert_array_equal(a.vertices, b.vertices)
    assert a.split == b.split
    assert not np.allclose(a.vertices, c.vertices)
    with pytest.raises(ValueError, match="unknown BEAMS components"):
        make_beams(components=["door"])


def test_faces_point_away_from_the_profile_inside():
    for component in COMPONENTS:
        axial, section, normal, _, faces = beam_mesh(component)
        points = np.column_stack([axial, section])
        face_normal = np.cross(points[faces[:, 1]] - points[faces[:, 0]], points[faces[:, 2]] - points[faces[:, 0]])
        outward = np.column_stack([np.zeros(len(normal)), normal])[faces].mean(1)
        assert np.all(np.einsum("ij,ij->i", face_normal, outward) > 0), component.name
