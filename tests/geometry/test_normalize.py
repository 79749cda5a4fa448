"""Coordinate normalizations of §8.1: ranges, round trips, GALLOP's norm_min / norm_max."""

from __future__ import annotations

import numpy as np
import pytest

from geometry_meshes import unit_sphere
from meshae.errors import MeshDataError
from meshae.geometry.normalize import (
    minmax_params,
    normalize_to_unit_cube,
    normalize_unit_area,
    vertex_areas,
)


@pytest.fixture()
def box_points():
    rng = np.random.default_rng(3)
    return rng.uniform([-2.0, 10.0, 0.0], [6.0, 12.0, 1.0], size=(500, 3))  # extents 8, 2, 1


def test_centered_keeps_aspect_and_inverts(box_points):
    normalized, params = normalize_to_unit_cube(box_points)
    low, high = normalized.min(axis=0), normalized.max(axis=0)
    assert np.isclose(low[0], -1.0) and np.isclose(high[0], 1.0)  # largest extent fills [-1, 1]
    extent = box_points.max(0) - box_points.min(0)
    assert np.allclose(high - low, 2.0 * extent / extent.max())  # ratios kept
    assert np.allclose(low + high, 0.0)  # centred
    assert np.allclose(params.invert(normalized), box_points, atol=1e-12)


def test_centered_without_aspect_fills_every_axis(box_points):
    normalized, params = normalize_to_unit_cube(box_points, keep_aspect=False)
    assert np.allclose(normalized.min(axis=0), -1.0) and np.allclose(normalized.max(axis=0), 1.0)
    assert np.allclose(params.invert(normalized), box_points, atol=1e-12)


def test_sequence_uses_one_global_transform(box_points):
    sequence = np.stack([box_points, box_points * 0.5, box_points + 3.0])
    normalized, params = normalize_to_unit_cube(sequence, method="minmax")
    assert np.isclose(normalized.min(), -1.0) and np.isclose(normalized.max(), 1.0)
    # the same transform for every frame: frame 1 is an exact linear image of frame 0
    assert np.allclose(params.apply(sequence[0]), normalized[0])
    assert np.allclose(params.invert(normalized), sequence, atol=1e-12)
    low, high = sequence.min(), sequence.max()
    assert np.allclose(normalized, 2 * (sequence - low) / (high - low) - 1)


@pytest.mark.shared_data
@pytest.mark.parametrize("animal", ["horse", "elephant"])
def test_gallop_norm_min_max_are_the_sequence_extremes(shared_data, animal):
    with np.load(shared_data / f"gallop/irregular/{animal}_gallop.npz") as data:
        sumner = data["vertices"].astype(np.float64) * float(data["scale_to_sumner"])
        norm_min, norm_max = float(data["norm_min"]), float(data["norm_max"])
    normalized, params = normalize_to_unit_cube(sumner, method="minmax")
    reference = minmax_params(norm_min, norm_max)
    assert np.allclose(params.center, reference.center, rtol=1e-7, atol=1e-7)
    assert np.isclose(float(params.scale), float(reference.scale), rtol=1e-7)
    assert np.isclose(normalized.min(), -1.0) and np.isclose(normalized.max(), 1.0)


def test_unit_area_and_area_weighted_centre():
    sphere = unit_sphere(3)
    moved = sphere.vertices * 3.0 + [1.0, -2.0, 5.0]
    normalized, params = normalize_unit_area(moved, sphere.faces)
    areas = vertex_areas(normalized, sphere.faces)
    assert np.isclose(areas.sum(), 1.0)
    assert np.allclose((areas[:, None] * normalized).sum(axis=0), 0.0, atol=1e-12)
    assert np.allclose(params.center, [1.0, -2.0, 5.0], atol=1e-9)
    # a sphere of area 1 has radius 1 / sqrt(4 pi) (up to the polyhedral area deficit)
    assert np.isclose(np.linalg.norm(normalized, axis=1).mean(), 1 / np.sqrt(4 * np.pi), rtol=5e-3)
    assert np.allclose(params.invert(normalized), moved, atol=1e-12)


def test_unit_area_per_frame_of_a_sequence():
    sphere = unit_sphere(2)
    sequence = np.stack([sphere.vertices, 2.0 * sphere.vertices + 1.0])
    normalized, params = normalize_unit_area(sequence, sphere.faces)
    assert params.scale.shape == (2, 1, 1) and params.center.shape == (2, 1, 3)
    assert np.allclose(vertex_areas(normalized, sphere.faces).sum(axis=-1), 1.0)
    assert np.allclose(normalized[0], normalized[1])
    assert np.allclose(params.invert(normalized), sequence, atol=1e-12)


def test_bad_input_is_refused():
    with pytest.raises(MeshDataError):
        normalize_to_unit_cube(np.zeros((4, 3)))
    with pytest.raises(MeshDataError):
        normalize_to_unit_cube(np.array([[0.0, np.nan, 0.0], [1.0, 1.0, 1.0]]))
    with pytest.raises(ValueError):
        normalize_to_unit_cube(np.eye(3), method="zscore")
    with pytest.raises(ValueError):
        minmax_params(1.0, 1.0)
    with pytest.raises(MeshDataError):
        normalize_unit_area(np.zeros((3, 3)), np.array([[0, 1, 2]]))
