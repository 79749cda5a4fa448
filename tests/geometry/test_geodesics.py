"""Heat-method geodesics (§2.2.2) against the great-circle distance on the unit sphere."""

from __future__ import annotations

import numpy as np
import pytest

from geometry_meshes import load_obj, two_disjoint_spheres, two_tetrahedra_sharing_an_edge, unit_sphere
from meshae.geometry.geodesics import GeodesicSolver


@pytest.fixture(scope="module")
def sphere():
    return unit_sphere(4)


@pytest.fixture(scope="module")
def sphere_solver(sphere):
    return GeodesicSolver(sphere)


def great_circle(vertices: np.ndarray, source: int) -> np.ndarray:
    unit = vertices / np.linalg.norm(vertices, axis=1, keepdims=True)
    return np.arccos(np.clip(unit @ unit[source], -1.0, 1.0))


@pytest.mark.parametrize("source", [0, 1000, 2561])
def test_sphere_distance_matches_great_circle(sphere, sphere_solver, source):
    distance = sphere_solver.distance(source)
    exact = great_circle(sphere.vertices, source)
    assert distance.shape == (sphere.n_vertices,) and distance[source] == 0.0
    away = exact > 0.5  # away from the source, where the heat method is smooth
    relative = np.abs(distance - exact)[away] / exact[away]
    assert relative.max() < 0.03
    assert np.abs(distance - exact).max() < 0.05  # everywhere, antipode included (pi)


def test_pairwise_and_multisource(sphere, sphere_solver):
    sources = [0, 7, 500]
    rows = sphere_solver.pairwise(sources)
    assert rows.shape == (3, sphere.n_vertices)
    assert np.allclose(rows[1], sphere_solver.distance(7))
    nearest = sphere_solver.distance(sources)
    exact = np.min([great_circle(sphere.vertices, s) for s in sources], axis=0)
    # the multi-source heat solve smooths most near the Voronoi borders between sources
    assert np.abs(nearest - exact).max() < 0.1 and np.abs(nearest - exact).mean() < 0.02
    assert np.all(nearest[sources] < 0.01)


def test_all_pairs_on_a_small_mesh():
    small = unit_sphere(2)
    distances = GeodesicSolver(small).all_pairs()
    assert distances.shape == (162, 162)
    assert np.allclose(distances, distances.T)
    assert np.allclose(np.diag(distances), 0.0)
    exact = np.arccos(np.clip(small.vertices @ small.vertices.T / np.outer(*[np.linalg.norm(small.vertices, axis=1)] * 2), -1, 1))
    assert np.abs(distances - exact).max() < 0.15  # coarse mesh


def test_all_pairs_refuses_large_meshes(sphere_solver, monkeypatch):
    import meshae.geometry.geodesics as geodesics

    monkeypatch.setattr(geodesics, "ALL_PAIRS_LIMIT", 1000)
    with pytest.raises(ValueError, match="all-pairs"):
        sphere_solver.all_pairs()


def test_other_components_are_unreachable():
    mesh = two_disjoint_spheres(2)
    solver = GeodesicSolver(mesh)
    distance = solver.distance(0)
    half = mesh.n_vertices // 2
    assert np.all(np.isfinite(distance[:half])) and np.all(np.isinf(distance[half:]))
    rows = solver.pairwise([0, half])
    assert np.isinf(rows[0, half:]).all() and np.isinf(rows[1, :half]).all()


def test_bad_sources(sphere_solver):
    with pytest.raises(IndexError):
        sphere_solver.distance(10**6)
    with pytest.raises(ValueError):
        sphere_solver.pairwise([])
    with pytest.raises(ValueError):
        sphere_solver.distance(0.5)


def test_nonmanifold_mesh_runs_on_the_tufted_cover():
    solver = GeodesicSolver(two_tetrahedra_sharing_an_edge())
    assert solver.method == "mesh"
    distance = solver.distance(0)
    assert np.all(np.isfinite(distance)) and distance[0] == 0 and np.all(distance[1:] > 0)


@pytest.mark.shared_data
def test_camel_reference_with_nonmanifold_edges(shared_data):
    mesh = load_obj(shared_data / "gallop/reference/camel/camel-gallop-reference.obj")
    solver = GeodesicSolver(mesh)
    distance = solver.distance(0)
    assert solver.method == "mesh" and np.all(np.isfinite(distance))
    # geodesic distance is never shorter than the straight line (the heat method's
    # smoothing underestimates by up to 6 % here, hence 0.9)
    euclid = np.linalg.norm(mesh.vertices - mesh.vertices[0], axis=1)
    far = euclid > 0.05 * np.linalg.norm(np.ptp(mesh.vertices, axis=0))
    assert np.all(distance[far] >= 0.9 * euclid[far])
    assert np.median(distance[far] / euclid[far]) > 1.0


def test_fallback_when_potpourri3d_refuses_the_mesh(monkeypatch):
    import potpourri3d

    def refuse(*args, **kwargs):
        raise RuntimeError("mesh is not manifold")

    monkeypatch.setattr(potpourri3d, "MeshHeatMethodDistanceSolver", refuse)
    small = unit_sphere(3)
    solver = GeodesicSolver(small)
    assert solver.method == "point_cloud"
    exact = great_circle(small.vertices, 0)
    assert np.abs(solver.distance(0) - exact).max() < 0.3  # distances through the cloud, roughly
    from meshae.errors import MeshDataError

    with pytest.raises(MeshDataError, match="not manifold"):
        GeodesicSolver(small, fallback=False)
