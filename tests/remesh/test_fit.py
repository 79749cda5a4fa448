"""Fitting a subdivided mesh to a target surface with SGD on the offsets ζ (§6.2.3)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from meshae.geometry.metrics import mesh_chamfer_distance
from meshae.remesh.fit import FitConfig, FitTarget, fit_semiregular, fit_vertices
from meshae.remesh.subdivide import check_semiregular, subdivide

OCTAHEDRON_V = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
OCTAHEDRON_F = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])


@pytest.fixture(scope="module")
def sphere_target():
    sphere = trimesh.creation.icosphere(4)
    return sphere, FitTarget(sphere.vertices, sphere.faces, pool_size=40_000, seed=0)


def test_chamfer_fit_of_an_octahedron_to_a_sphere(sphere_target):
    sphere, target = sphere_target
    sr = subdivide(OCTAHEDRON_V, OCTAHEDRON_F, 3)
    config = FitConfig(loss="chamfer", iterations=150, n_samples=2000, torch_threads=1)
    fitted, record = fit_semiregular(sr, target, config)
    before = mesh_chamfer_distance((sr.vertices, sr.faces), (sphere.vertices, sphere.faces), n_samples=5000)
    after = mesh_chamfer_distance((fitted.vertices, fitted.faces), (sphere.vertices, sphere.faces), n_samples=5000)
    assert after < before / 30  # 0.19 -> ~0.003 (the edge term w_E = 1 keeps it slightly inside)
    radius = np.linalg.norm(fitted.vertices, axis=1)
    assert 0.95 < radius.min() and radius.max() < 1.01
    assert check_semiregular(fitted) == []
    assert fitted.level == 3 and fitted.n_faces == 8 * 4**3
    assert record.iterations == len(record.history["total"]) <= 150
    assert record.history["distance"][-10:].mean() < record.history["distance"][:3].mean() / 10
    assert np.all(record.history["edge"] > 0) and np.all(record.history["boundary"] == 0)


def test_ot_fit_reduces_the_distance_and_plateau_stops_early(sphere_target):
    sphere, target = sphere_target
    sr = subdivide(OCTAHEDRON_V, OCTAHEDRON_F, 2)
    config = FitConfig(loss="ot", iterations=25, ot_points=200, lr=3.0, w_edge=1e-4, w_laplacian=0.01, torch_threads=1)
    fitted, record = fit_semiregular(sr, target, config)
    before = mesh_chamfer_distance((sr.vertices, sr.faces), (sphere.vertices, sphere.faces), n_samples=3000)
    after = mesh_chamfer_distance((fitted.vertices, fitted.faces), (sphere.vertices, sphere.faces), n_samples=3000)
    assert after < before / 3
    # a target already reached: the smoothed loss stops improving and the fit ends on the plateau
    flat = FitConfig(loss="chamfer", iterations=400, n_samples=500, lr=1e-6, patience=20, torch_threads=1)
    record = fit_vertices(sphere.vertices, sphere.faces, target, flat)
    assert record.stop_reason == "plateau" and record.iterations < 100


def test_geodesic_and_boundary_variants_run_on_an_open_mesh():
    cylinder = trimesh.creation.cylinder(radius=0.5, height=1.0, sections=32)
    keep = np.abs(cylinder.face_normals[:, 2]) < 0.5  # drop the caps: an open tube
    tube = trimesh.Trimesh(cylinder.vertices, cylinder.faces[keep], process=True)
    target = FitTarget(tube.vertices, tube.faces, pool_size=20_000)
    shrunk = tube.vertices * np.array([0.8, 0.8, 0.7])
    config = FitConfig(loss="geodesic_chamfer", iterations=60, n_samples=1000, w_boundary=1.0,
                       n_boundary_samples=300, t_geod=0.3, n_landmarks=32, torch_threads=1)
    record = fit_vertices(shrunk, tube.faces, target, config)
    assert np.all(record.history["boundary"] > 0)
    z = record.vertices[:, 2]
    assert z.max() - z.min() > 0.8  # the rims were pulled out towards the target's (height 1)
    with pytest.raises(ValueError, match="boundary loss"):
        sphere = trimesh.creation.icosphere(1)
        fit_vertices(sphere.vertices, sphere.faces, FitTarget(sphere.vertices, sphere.faces, pool_size=1000),
                     FitConfig(w_boundary=1.0, iterations=1))


def test_divergent_steps_are_undone_and_bad_settings_rejected(sphere_target):
    _, target = sphere_target
    sr = subdivide(OCTAHEDRON_V, OCTAHEDRON_F, 1)
    wild = FitConfig(loss="chamfer", iterations=200, n_samples=300, lr=1e30, momentum=0.0, torch_threads=1)
    record = fit_vertices(sr.vertices, sr.faces, target, wild)
    assert record.stop_reason == "non-finite loss"
    assert np.isfinite(record.vertices).all()
    with pytest.raises(ValueError, match="loss must be one of"):
        FitConfig(loss="hausdorff")
    with pytest.raises(ValueError, match="unknown settings"):
        FitConfig.from_mapping({"loss": "chamfer", "learning_rate": 1.0})
    with pytest.raises(ValueError, match="NaN"):
        fit_vertices(np.full((6, 3), np.nan), OCTAHEDRON_F, target, FitConfig(iterations=1))


def test_vertex_samples_fit_the_sphere_and_ignore_unreferenced_vertices():
    """ir_samples="vertices": the irregular side's chamfer samples are its (referenced) vertices."""
    sphere = trimesh.creation.icosphere(4)
    vertices = np.vstack([sphere.vertices, [[10.0, 10.0, 10.0]]])  # an unreferenced vertex far away
    target = FitTarget(vertices, sphere.faces, pool_size=40_000, seed=0)
    assert len(target.used_vertices) == len(sphere.vertices)
    sr = subdivide(OCTAHEDRON_V, OCTAHEDRON_F, 3)
    config = FitConfig(loss="chamfer", iterations=150, n_samples=2000, ir_samples="vertices", torch_threads=1)
    fitted, _ = fit_semiregular(sr, target, config)
    after = mesh_chamfer_distance((fitted.vertices, fitted.faces), (sphere.vertices, sphere.faces), n_samples=5000)
    before = mesh_chamfer_distance((sr.vertices, sr.faces), (sphere.vertices, sphere.faces), n_samples=5000)
    assert after < before / 30
    radius = np.linalg.norm(fitted.vertices, axis=1)
    assert 0.95 < radius.min() and radius.max() < 1.01
    with pytest.raises(ValueError, match="ir_samples"):
        FitConfig(ir_samples="faces")
