"""Losses (§6.2.1, eqs. 6.5–6.9) and regularizers (§6.2.2, eqs. 6.10–6.13) on analytic cases."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import trimesh

from meshae.remesh import losses as L
from meshae.remesh import regularizers as R


def _grid_points(n: int = 6, spacing: float = 1.0) -> torch.Tensor:
    axis = torch.arange(n, dtype=torch.float64) * spacing
    return torch.cartesian_prod(axis, axis, axis)


def _triangle_grid(n: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """Regular (equilateral) triangle grid in the plane z = 0, ``n x n`` vertices."""
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    vertices = np.stack([i + 0.5 * j, j * np.sqrt(3) / 2, np.zeros_like(i, dtype=float)], -1).reshape(-1, 3)
    index = (i * n + j)[:-1, :-1].ravel()
    faces = np.concatenate([np.stack([index, index + n, index + 1], 1), np.stack([index + 1, index + n, index + n + 1], 1)])
    return vertices.astype(float), faces


def test_chamfer_is_zero_on_identical_sets_and_twice_the_squared_shift():
    points = _grid_points()
    assert float(L.chamfer_loss(points, points.clone())) == 0.0
    shift = torch.tensor([0.1, -0.05, 0.02], dtype=torch.float64)
    moved = (points + shift).requires_grad_()
    value = L.chamfer_loss(points, moved)
    # every point's nearest neighbour is its own copy (shift < half the spacing): 2 |t|^2
    assert float(value.detach()) == pytest.approx(2 * float(shift @ shift), rel=1e-12)
    value.backward()
    # d/dy of (1/N Σ |x - y|² + 1/N Σ |y - x|²) = 4 (y - x) / N for each point
    expected = 4 * shift / len(points)
    assert torch.allclose(moved.grad, expected.expand_as(moved.grad), atol=1e-15)


def test_nearest_squared_distances_match_brute_force():
    generator = torch.Generator().manual_seed(0)
    query, reference = torch.rand(300, 3, generator=generator), torch.rand(400, 3, generator=generator)
    distances, index = L.nearest_squared_distances(query, reference)
    brute = torch.cdist(query, reference) ** 2
    assert torch.allclose(distances, brute.min(1).values, atol=1e-6)
    assert torch.equal(index, brute.argmin(1))
    chunked, chunked_index = L.nearest_squared_distances(query, reference, method="cdist", chunk=64)
    assert torch.equal(chunked_index, index) and torch.allclose(chunked, distances)


def test_surface_samples_lie_on_the_mesh_and_carry_gradients():
    sphere = trimesh.creation.icosphere(2)
    vertices = torch.tensor(sphere.vertices, requires_grad=True)
    faces = torch.tensor(sphere.faces)
    points, face_ids, barycentric = L.sample_surface_points(vertices, faces, 2000, torch.Generator().manual_seed(1))
    assert points.shape == (2000, 3)
    assert torch.all(barycentric >= 0) and torch.allclose(barycentric.sum(1), torch.ones(2000, dtype=torch.float64))
    _, distance, _ = trimesh.proximity.closest_point(sphere, points.detach().numpy())
    assert distance.max() < 1e-9
    points.sum().backward()
    assert torch.allclose(vertices.grad.sum(0), torch.full((3,), 2000.0, dtype=torch.float64))


def test_sinkhorn_of_a_translation_is_half_the_squared_shift():
    generator = torch.Generator().manual_seed(0)
    points = torch.rand(150, 3, generator=generator, dtype=torch.float64)
    shift = torch.tensor([0.3, 0.1, 0.0], dtype=torch.float64)
    loss = L.SinkhornLoss(blur=0.01, scaling=0.5, backend="tensorized")
    assert float(loss(points, points + shift)) == pytest.approx(0.5 * float(shift @ shift), rel=2e-3)
    assert abs(float(loss(points, points.clone()))) < 1e-8


def test_boundary_chamfer_between_open_cylinders_of_different_radius():
    angle = np.linspace(0, 2 * np.pi, 32, endpoint=False)

    def cylinder(radius: float) -> tuple[np.ndarray, np.ndarray]:
        ring = np.stack([radius * np.cos(angle), radius * np.sin(angle)], 1)
        vertices = np.concatenate([np.c_[ring, np.zeros(32)], np.c_[ring, np.ones(32)]])
        k = np.arange(32)
        faces = np.concatenate([np.stack([k, (k + 1) % 32, k + 32], 1), np.stack([(k + 1) % 32, (k + 1) % 32 + 32, k + 32], 1)])
        return vertices, faces

    from meshae.geometry.topology import boundary_edges

    (v_ir, f_ir), (v_sr, f_sr) = cylinder(1.0), cylinder(1.1)
    b_ir, b_sr = np.unique(boundary_edges(f_ir)), np.unique(boundary_edges(f_sr))
    assert len(b_ir) == 64 and len(b_sr) == 64  # two rims of 32 vertices each
    value = L.boundary_chamfer_loss(torch.tensor(v_ir[b_ir]), torch.tensor(v_sr[b_sr]))
    assert float(value) == pytest.approx(2 * 0.1**2, rel=1e-9)  # rims 0.1 apart, both directions


def test_geodesic_factor_is_one_nearby_and_threshold_over_distance_far_away():
    vertices, faces = _triangle_grid(11)
    vertices = vertices / 10.0  # spacing 0.1, geodesic = Euclidean on the flat grid
    weights = L.GeodesicWeights.build(vertices, faces, threshold=0.2, n_landmarks=len(vertices))
    source = np.array([0, 0])
    matched = np.array([vertices[1], vertices[6]])  # 0.1 and 0.6 away from vertex 0
    factors = weights.factors(source, matched)
    assert factors[0] == pytest.approx(1.0)
    assert factors[1] == pytest.approx(0.2 / 0.6, rel=0.05)


def test_geodesic_factor_down_weights_matches_across_a_fold():
    # a strip folded into a U (arms 0.1 apart in space, about 1.1 apart along the surface)
    radius, arm = 0.05, 0.5
    u = np.linspace(0.0, 2 * arm + np.pi * radius, 81)
    v = np.linspace(0.0, 0.2, 5)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    theta = np.clip((uu - arm) / radius, 0.0, np.pi)
    x = np.where(uu < arm, uu, np.where(theta < np.pi, arm + radius * np.sin(theta), arm - (uu - arm - np.pi * radius)))
    z = np.where(uu < arm, 0.0, radius - radius * np.cos(theta))
    vertices = np.stack([x, vv, z], -1).reshape(-1, 3)
    index = (np.arange(81)[:, None] * 5 + np.arange(5)[None, :])[:-1, :-1].ravel()
    faces = np.concatenate([np.stack([index, index + 5, index + 1], 1), np.stack([index + 1, index + 5, index + 6], 1)])
    weights = L.GeodesicWeights.build(vertices, faces, threshold=0.2, n_landmarks=200)
    lower = np.flatnonzero((uu.ravel() < 0.3) & (uu.ravel() > 0.1))
    upper_match = vertices[lower] + np.array([0.0, 0.0, 2 * radius])  # the other arm, right above
    geodesic = 2 * (arm - uu.ravel()[lower]) + np.pi * radius  # along the arm, round the fold, back
    assert np.allclose(weights.factors(lower, upper_match), 0.2 / geodesic, rtol=0.1)
    assert np.allclose(weights.factors(lower, vertices[lower] + np.array([0.0, 0.0, 0.01])), 1.0)


# --------------------------------------------------------------------------- regularizers


def test_edge_loss_is_mean_squared_length_and_zero_at_the_target_length():
    vertices, faces = _triangle_grid(5)
    topology = R.mesh_topology(faces, len(vertices))
    v = torch.tensor(vertices)
    assert float(R.edge_length_loss(v, topology)) == pytest.approx(1.0)  # all edges have length 1 (6.10)
    assert float(R.edge_length_loss(v, topology, target_length=1.0)) == pytest.approx(0.0, abs=1e-24)
    assert float(R.edge_length_loss(2 * v, topology, target_length=1.0)) == pytest.approx(1.0)


def test_laplacian_vanishes_inside_a_flat_regular_grid_only():
    vertices, faces = _triangle_grid(6)
    topology = R.mesh_topology(faces, len(vertices))
    laplacian = R.uniform_laplacian(torch.tensor(vertices), topology).numpy()
    interior = topology.degree.numpy() == 6
    assert interior.sum() == 16  # the 4 x 4 inner vertices of a 6 x 6 grid
    assert np.abs(laplacian[interior]).max() < 1e-12
    assert np.linalg.norm(laplacian[~interior], axis=1).min() > 0.1  # boundary vertices are not centred
    bumped = vertices.copy()
    centre = int(np.flatnonzero(interior)[5])
    bumped[centre, 2] = 0.6
    # the bump gives (L V)_centre = (0, 0, -0.6) and 6 neighbours with +0.1 each
    expected = (0.6**2 + 6 * 0.1**2 + (np.linalg.norm(laplacian, axis=1) ** 2).sum()) / len(vertices)
    assert float(R.laplacian_loss(torch.tensor(bumped), topology)) == pytest.approx(expected, rel=1e-9)


def test_normal_consistency_is_zero_for_a_plane_and_one_for_a_right_angle_fold():
    vertices, faces = _triangle_grid(5)
    topology = R.mesh_topology(faces, len(vertices))
    assert float(R.normal_consistency_loss(torch.tensor(vertices), topology)) == pytest.approx(0.0, abs=1e-12)
    square = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    folded = np.array([[0, 1, 2], [1, 0, 3]])  # share edge (0, 1); faces in planes z=0 and y=0
    topo_fold = R.mesh_topology(folded, 4)
    assert topo_fold.face_pairs.shape == (1, 2)
    assert float(R.normal_consistency_loss(torch.tensor(square), topo_fold)) == pytest.approx(1.0)


def test_regularizers_are_differentiable():
    sphere = trimesh.creation.icosphere(1)
    topology = R.mesh_topology(sphere.faces, len(sphere.vertices))
    v = torch.tensor(sphere.vertices * (1 + 0.1 * np.random.default_rng(0).random((len(sphere.vertices), 1))), requires_grad=True)
    total = R.edge_length_loss(v, topology) + R.laplacian_loss(v, topology) + R.normal_consistency_loss(v, topology)
    total.backward()
    assert torch.isfinite(v.grad).all() and float(v.grad.abs().sum()) > 0
