"""Mesh distances of §2.2.1 (eqs. 2.3–2.6) and RecErr (eq. 8.1) on cases with known answers."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import trimesh
from scipy.spatial import cKDTree

from meshae.geometry.mesh import Mesh
from meshae.geometry.metrics import (
    chamfer_distance,
    common_error_split,
    hausdorff_distance,
    mesh_chamfer_distance,
    point_to_surface_distance,
    reconstruction_error,
    remeshing_hausdorff,
    sample_surface,
    sinkhorn_ot_distance,
    sinkhorn_ot_points,
    vertex_areas,
    vertex_mse,
)


def square_grid(k: int) -> tuple[np.ndarray, np.ndarray]:
    """The unit square in the z=0 plane as a k x k vertex grid of 2 (k-1)^2 triangles."""
    u, v = np.meshgrid(np.linspace(0, 1, k), np.linspace(0, 1, k), indexing="ij")
    vertices = np.stack([u.ravel(), v.ravel(), np.zeros(k * k)], axis=1)
    i, j = np.meshgrid(np.arange(k - 1), np.arange(k - 1), indexing="ij")
    corner = (i * k + j).ravel()
    faces = np.concatenate(
        [
            np.stack([corner, corner + k, corner + k + 1], axis=1),
            np.stack([corner, corner + k + 1, corner + 1], axis=1),
        ]
    )
    return vertices, faces


# --------------------------------------------------------------------------- eq. (2.3), eq. (8.1)


def test_vertex_mse_and_recerr_of_a_uniform_displacement():
    rng = np.random.default_rng(0)
    vertices = rng.normal(size=(50, 3))
    d = np.array([0.3, -0.4, 1.2])  # |d|^2 = 1.69
    assert vertex_mse(vertices, vertices + d) == pytest.approx(1.69)
    assert reconstruction_error(vertices, vertices + d) == pytest.approx(50 * 1.69)


def test_batches_give_one_value_per_shape():
    rng = np.random.default_rng(1)
    frames = rng.normal(size=(4, 30, 3))
    shift = np.arange(4.0)[:, None, None] * np.array([0.0, 0.0, 0.5])  # frame t moved by 0.5 t
    expected_squared = (0.5 * np.arange(4.0)) ** 2
    assert reconstruction_error(frames, frames + shift).shape == (4,)
    np.testing.assert_allclose(reconstruction_error(frames, frames + shift), 30 * expected_squared)
    np.testing.assert_allclose(vertex_mse(frames, frames + shift), expected_squared)
    # one reference against a sequence of reconstructions broadcasts
    np.testing.assert_allclose(reconstruction_error(frames[0], frames[0] + shift), 30 * expected_squared)


def test_recerr_on_torch_is_differentiable():
    target = torch.zeros(10, 3, dtype=torch.float64)
    moved = torch.full((10, 3), 0.1, dtype=torch.float64, requires_grad=True)
    error = reconstruction_error(target, moved)
    error.backward()
    assert float(error.detach()) == pytest.approx(10 * 0.03)
    torch.testing.assert_close(moved.grad, torch.full((10, 3), 0.2, dtype=torch.float64))


def test_mismatched_shapes_raise_a_clear_error():
    with pytest.raises(ValueError, match="V has 10 vertices but V_rec has 9"):
        reconstruction_error(np.zeros((10, 3)), np.zeros((9, 3)))
    with pytest.raises(ValueError, match=r"V_rec must have shape \(\.\.\., n, 3\)"):
        vertex_mse(np.zeros((10, 3)), np.zeros((10, 2)))
    with pytest.raises(ValueError, match="batch dimensions"):
        vertex_mse(np.zeros((4, 10, 3)), np.zeros((3, 10, 3)))
    with pytest.raises(ValueError, match=r"points_b must be a point set of shape \(N, 3\)"):
        chamfer_distance(np.zeros((5, 3)), np.zeros((5, 2)))
    with pytest.raises(ValueError, match="points_a is empty"):
        chamfer_distance(np.zeros((0, 3)), np.zeros((5, 3)))
    with pytest.raises(ValueError, match=r"weights must have shape \(5,\)"):
        sinkhorn_ot_points(np.zeros((5, 3)), np.zeros((4, 3)), weights_a=np.ones(4))
    vertices, faces = square_grid(3)
    with pytest.raises(ValueError, match="method must be 'surface' or 'samples'"):
        hausdorff_distance(vertices, faces, vertices, faces, method="exact")
    with pytest.raises(ValueError, match="face indices out of range"):
        hausdorff_distance(vertices, faces + 100, vertices, faces)


# --------------------------------------------------------------------------- eq. (2.4)


def test_chamfer_of_a_set_with_itself_is_zero():
    points = np.random.default_rng(2).random((300, 3))
    assert chamfer_distance(points, points) == 0.0


def test_chamfer_of_two_single_points_is_twice_the_squared_distance():
    assert chamfer_distance([[0.0, 0.0, 0.0]], [[0.0, 3.0, 4.0]]) == pytest.approx(2 * 25.0)


def test_chamfer_of_a_slightly_shifted_copy():
    # grid of spacing 1 moved by |t| = 0.1: every nearest neighbour is the shifted partner
    points = np.stack(np.meshgrid(*[np.arange(5.0)] * 3, indexing="ij"), axis=-1).reshape(-1, 3)
    t = np.array([0.06, 0.0, 0.08])
    assert chamfer_distance(points, points + t) == pytest.approx(2 * 0.01)


def test_chamfer_hand_computed():
    # A -> B: (1 + 5) / 2 = 3;  B -> A: min(1, 5) = 1
    a = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0]]
    b = [[0.0, 1.0, 0.0]]
    assert chamfer_distance(a, b) == pytest.approx(4.0)
    assert chamfer_distance(b, a) == pytest.approx(4.0)


def test_mesh_chamfer_of_parallel_planes():
    # sampled planes at distance h: 2 h^2 plus twice the mean squared in-plane NN distance of
    # a Poisson sample, 1 / (pi * density) = 1.6e-5 for 20k samples on the unit square
    vertices, faces = square_grid(5)
    h = 0.1
    distance = mesh_chamfer_distance(Mesh(vertices, faces), (vertices + [0, 0, h], faces), 20_000, seed=3)
    assert 2 * h**2 < distance < 2 * h**2 + 2e-4
    assert distance == mesh_chamfer_distance((vertices, faces), (vertices + [0, 0, h], faces), 20_000, seed=3)


# --------------------------------------------------------------------------- surface sampling


def test_samples_lie_on_the_sphere_mesh_and_are_reproducible():
    sphere = trimesh.creation.icosphere(subdivisions=2)
    vertices, faces = sphere.vertices, sphere.faces
    points, face_ids, barycentric = sample_surface(vertices, faces, 2000, seed=7)
    assert points.shape == (2000, 3) and face_ids.shape == (2000,) and barycentric.shape == (2000, 3)
    distances, _, _ = point_to_surface_distance(points, vertices, faces)
    assert distances.max() < 1e-12
    assert (barycentric >= -1e-12).all()
    np.testing.assert_allclose(barycentric.sum(axis=1), 1.0)
    np.testing.assert_allclose(np.einsum("nk,nkd->nd", barycentric, vertices[faces[face_ids]]), points)
    again, _, _ = sample_surface(vertices, faces, 2000, seed=7)
    other, _, _ = sample_surface(vertices, faces, 2000, seed=8)
    np.testing.assert_array_equal(points, again)
    assert not np.allclose(points, other)


def test_sample_counts_follow_face_areas():
    # areas 0.5 and 1.5: a fraction 1/4 of the samples on the first (std 0.003 at 20k samples)
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 0, 0], [8, 0, 0], [5, 1, 0]], dtype=float)
    faces = np.array([[0, 1, 2], [3, 4, 5]])
    _, face_ids, _ = sample_surface(vertices, faces, 20_000, seed=0)
    assert np.mean(face_ids == 0) == pytest.approx(0.25, abs=0.015)


def test_vertex_areas_follow_the_one_third_rule():
    vertices = np.array([[0, 0, 0], [2, 0, 0], [0, 3, 0], [2, 3, 0], [9, 9, 9]], dtype=float)
    faces = np.array([[0, 1, 2], [1, 3, 2]])  # two triangles of area 3; vertex 4 unreferenced
    np.testing.assert_allclose(vertex_areas(vertices, faces), [1, 2, 2, 1, 0])
    np.testing.assert_allclose(vertex_areas(vertices, faces, normalize=True), np.array([1, 2, 2, 1, 0]) / 6)
    sphere = trimesh.creation.icosphere(subdivisions=3)
    assert vertex_areas(sphere.vertices, sphere.faces).sum() == pytest.approx(sphere.area)
    torch_areas = vertex_areas(torch.tensor(vertices), faces, normalize=True)
    np.testing.assert_allclose(torch_areas.numpy(), np.array([1, 2, 2, 1, 0]) / 6)


# --------------------------------------------------------------------------- eq. (2.5)


def test_point_to_surface_distance_of_points_above_a_triangle():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
    faces = np.array([[0, 1, 2]])
    points = np.array([[0.2, 0.3, 0.5], [0.1, 0.1, -2.0], [2.0, 0.0, 1.0]])
    distances, face_ids, closest = point_to_surface_distance(points, vertices, faces)
    np.testing.assert_allclose(distances, [0.5, 2.0, np.sqrt(2.0)])
    np.testing.assert_allclose(closest, [[0.2, 0.3, 0.0], [0.1, 0.1, 0.0], [1.0, 0.0, 0.0]], atol=1e-12)
    np.testing.assert_array_equal(face_ids, [0, 0, 0])


@pytest.mark.parametrize("method", ["surface", "samples"])
def test_hausdorff_of_a_shifted_square(method):
    vertices, faces = square_grid(6)
    h = 0.25
    shifted = vertices + [0.0, 0.0, h]
    assert hausdorff_distance(vertices, faces, shifted, faces, method=method) == pytest.approx(h)
    assert hausdorff_distance(vertices, faces, shifted, faces, method=method, squared=True) == pytest.approx(h**2)
    assert remeshing_hausdorff(vertices, faces, shifted, faces, method=method) == pytest.approx(36 * h)


def test_hausdorff_is_symmetric_and_takes_the_worse_side():
    # lifting the centre vertex of a 3x3 grid by h: it is h from the flat square, while every
    # flat vertex is closer than h to the tent, so d_H = h from the lifted side only
    vertices, faces = square_grid(3)
    lifted = vertices.copy()
    lifted[4, 2] = 0.3
    exact = hausdorff_distance(vertices, faces, lifted, faces)
    assert exact == pytest.approx(0.3)
    assert hausdorff_distance(lifted, faces, vertices, faces) == pytest.approx(0.3)
    flat_to_tent, _, _ = point_to_surface_distance(vertices, lifted, faces)
    assert flat_to_tent.max() < 0.3


def test_sampled_hausdorff_bounds_the_exact_one_on_the_horse(shared_data):
    data = np.load(shared_data / "gallop" / "irregular" / "horse_gallop.npz")
    faces = data["faces"]
    frame0, frame1 = data["vertices"][0].astype(float), data["vertices"][1].astype(float)
    assert hausdorff_distance(frame0, faces, frame0, faces) == 0.0
    exact = hausdorff_distance(frame0, faces, frame1, faces)
    sampled = hausdorff_distance(frame0, faces, frame1, faces, method="samples", n_samples=50_000)
    assert 0 < exact <= sampled < 1.5 * exact


# --------------------------------------------------------------------------- eq. (2.6)


def test_sinkhorn_of_identical_clouds_is_zero():
    points = np.random.default_rng(4).random((400, 3))
    assert abs(sinkhorn_ot_points(points, points, blur=0.01, dtype=torch.float64)) < 1e-9
    assert abs(sinkhorn_ot_points(points, points, blur=0.01)) < 1e-6  # float32 by default


def test_sinkhorn_of_a_translate_is_half_the_squared_shift():
    # For C = |x-y|^2/2 the (entropic) OT cost of a translate is OT(a, a) + |t|^2/2, so the
    # debiased divergence is |t|^2/2 up to the Sinkhorn iterations' accuracy (here < 1e-3 relative).
    rng = np.random.default_rng(5)
    points = rng.random((400, 3))
    weights = rng.random(400) + 0.5
    t = np.array([0.05, -0.02, 0.03])
    value = sinkhorn_ot_points(points, points + t, weights, weights, blur=0.01, dtype=torch.float64)
    assert value == pytest.approx(0.5 * t @ t, rel=1e-3)
    assert sinkhorn_ot_points(points, points + t, weights, weights, blur=0.01) == pytest.approx(value, rel=1e-4)


def test_sinkhorn_gradient_sums_to_the_mean_difference():
    # With marginal weights summing to 1, the gradient of the divergence with respect to the
    # first cloud sums to mean(x) - mean(y) (the barycentric-projection gradient, [FSV+19]).
    rng = np.random.default_rng(6)
    x = torch.tensor(rng.random((300, 3)), requires_grad=True)
    t = torch.tensor([0.1, 0.0, -0.05], dtype=torch.float64)
    y = x.detach() + t
    loss = sinkhorn_ot_points(x, y, blur=0.01)
    loss.backward()
    torch.testing.assert_close(x.grad.sum(0), -t, atol=1e-3 * float(t.norm()), rtol=0)


def test_mesh_ot_uses_area_weights_and_sees_a_translation():
    vertices, faces = square_grid(8)
    t = np.array([0.0, 0.1, 0.2])
    value = sinkhorn_ot_distance(
        vertices, faces, vertices + t, faces, blur=0.01, max_points=None, dtype=torch.float64
    )
    assert value == pytest.approx(0.5 * t @ t, rel=1e-3)
    assert abs(sinkhorn_ot_distance(vertices, faces, vertices, faces, dtype=torch.float64)) < 1e-9
    # torch vertices: a differentiable value equal to the numpy one
    torch_value = sinkhorn_ot_distance(
        torch.tensor(vertices, requires_grad=True), faces, vertices + t, faces, blur=0.01, max_points=None
    )
    assert torch_value.requires_grad and torch_value.dtype == torch.float64
    single = sinkhorn_ot_distance(
        torch.tensor(vertices, dtype=torch.float32, requires_grad=True), faces, vertices + t, faces, blur=0.01
    )
    assert single.dtype == torch.float32 and single.requires_grad
    assert float(single.detach()) == pytest.approx(value, rel=1e-4)
    assert float(torch_value.detach()) == pytest.approx(value, rel=1e-9)


def test_mesh_ot_subsampling_quantizes_the_measure():
    from meshae.geometry.metrics import _subsample_measure

    sphere = trimesh.creation.icosphere(subdivisions=3)  # 642 vertices
    vertices, faces = sphere.vertices, sphere.faces
    weights = vertex_areas(vertices, faces, normalize=True)
    kept, kept_weights = _subsample_measure(vertices, weights, 100, np.random.default_rng(0))
    assert kept.shape == (100, 3) and kept_weights.shape == (100,)
    assert kept_weights.sum() == pytest.approx(1.0)
    assert (kept_weights > 0).all()  # every kept atom owns at least its own cell
    assert (cKDTree(vertices).query(kept)[0] == 0).all()  # atoms are input vertices

    # scaling the unit sphere by 1.1 (a radial map) costs |0.1 v|^2 / 2 = 0.005; quantizing onto
    # fewer atoms adds a positive bias that shrinks as max_points grows
    scaled = 1.1 * vertices
    full = sinkhorn_ot_distance(vertices, faces, scaled, faces, blur=0.05, max_points=None)
    assert full == pytest.approx(0.005, rel=0.01)
    sub = [
        sinkhorn_ot_distance(vertices, faces, scaled, faces, blur=0.05, max_points=k, seed=1)
        for k in (150, 300, 600)
    ]
    assert full < sub[2] < sub[1] < sub[0]
    assert sub[2] < 1.3 * full
    assert sub[1] == sinkhorn_ot_distance(vertices, faces, scaled, faces, blur=0.05, max_points=300, seed=1)


def test_common_error_split_separates_a_bias_shared_by_all_frames_from_zero_mean_noise():
    rng = np.random.default_rng(3)
    frames = rng.normal(size=(6, 40, 3))
    bias = rng.normal(scale=0.5, size=(40, 3))
    noise = rng.normal(scale=0.1, size=(6, 40, 3))
    noise -= noise.mean(axis=0)  # zero mean over frames: all of it varies
    mean, common, varying = common_error_split(frames, frames + bias + noise)
    assert mean == pytest.approx(float(reconstruction_error(frames, frames + bias + noise).mean()))
    assert common == pytest.approx(float((bias ** 2).sum()))
    assert varying == pytest.approx(float((noise ** 2).sum(axis=(1, 2)).mean()))
    assert common_error_split(frames, frames + noise)[1] == pytest.approx(0.0, abs=1e-20)
    with pytest.raises(ValueError, match=r"\(T, n, 3\)"):
        common_error_split(frames[0], frames[0] + bias)
