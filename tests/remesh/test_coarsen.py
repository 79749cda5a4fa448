"""Tests for the adapted Garland–Heckbert coarsening (§6.1, eqs. 6.1–6.3)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from meshae.geometry.topology import nonmanifold_vertices
from meshae.remesh.coarsen import _contraction_targets, coarsen


def _edge_counts(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.unique(np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0, return_counts=True)


def _euler(faces: np.ndarray) -> int:
    edges, _ = _edge_counts(faces)
    return len(np.unique(faces)) - len(edges) + len(faces)


def _components(faces: np.ndarray, n: int) -> np.ndarray:
    graph = coo_matrix((np.ones(faces.size), (faces.ravel(), np.roll(faces, 1, axis=1).ravel())), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def _assert_manifold(faces: np.ndarray, n: int) -> None:
    _, counts = _edge_counts(faces)
    assert counts.max() <= 2, f"{int((counts > 2).sum())} non-manifold edges"
    pinched = nonmanifold_vertices(faces, n)
    assert len(pinched) == 0, f"{len(pinched)} non-manifold vertices"


def _plane_grid(n: int, warp: bool = False) -> tuple[np.ndarray, np.ndarray]:
    x, y = np.meshgrid(np.linspace(0, 1, n + 1), np.linspace(0, 1, n + 1), indexing="ij")
    if warp:
        x = x**2  # denser columns near x = 0
    vertices = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    faces = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return vertices, faces


def test_optimal_position_solves_the_quadric():
    def plane(normal, offset):
        p = np.append(normal, -offset)
        return np.outer(p, p)

    three = plane([1, 0, 0], 1) + plane([0, 1, 0], 2) + plane([0, 0, 1], 3)
    one = plane([0, 0, 1], 0)
    quadrics = np.stack([three, one])
    first = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    second = np.array([[2.0, 4.0, 6.0], [1.0, 0.0, 1.0]])
    position, error = _contraction_targets(quadrics, first, second)
    np.testing.assert_allclose(position[0], [1, 2, 3], atol=1e-12)  # the planes' intersection
    assert error[0] == pytest.approx(0.0, abs=1e-12)
    # a single plane is singular: the best of end points and midpoint, here the end point on z = 0
    np.testing.assert_allclose(position[1], [0, 0, 0])
    assert error[1] == 0.0


def test_icosphere_to_100_faces_stays_a_closed_sphere():
    sphere = trimesh.creation.icosphere(subdivisions=4)  # 5120 faces, radius 1
    result = coarsen(sphere.vertices, sphere.faces, 100)
    assert len(result.faces) == 100
    assert result.collapses == (5120 - 100) // 2  # closed manifold: two faces per contraction
    _, counts = _edge_counts(result.faces)
    assert (counts == 2).all()  # closed, edge-manifold
    _assert_manifold(result.faces, len(result.vertices))
    assert _euler(result.faces) == 2
    radial_error = np.abs(np.linalg.norm(result.vertices, axis=1) - 1.0)
    assert radial_error.max() < 0.05
    mesh = trimesh.Trimesh(result.vertices, result.faces, process=False)
    assert mesh.is_winding_consistent and mesh.volume > 0.85 * (4 / 3 * np.pi)
    # every original vertex maps to a nearby coarse vertex
    assert result.vertex_map.shape == (len(sphere.vertices),)
    assert set(result.vertex_map.tolist()) == set(range(len(result.vertices)))
    moved = np.linalg.norm(result.vertices[result.vertex_map] - sphere.vertices, axis=1)
    assert moved.max() < 0.8


def test_odd_target_on_a_closed_mesh_ends_one_below():
    sphere = trimesh.creation.icosphere(subdivisions=2)  # 320 faces
    assert len(coarsen(sphere.vertices, sphere.faces, 101).faces) == 100
    assert len(coarsen(sphere.vertices, sphere.faces, 100).faces) == 100


def test_open_plane_keeps_its_border():
    vertices, faces = _plane_grid(30)
    result = coarsen(vertices, faces, 200, edge_weight=1.0)
    assert 199 <= len(result.faces) <= 200
    _, counts = _edge_counts(result.faces)
    boundary = np.unique(_edge_counts(result.faces)[0][counts == 1])
    assert len(boundary) > 0
    border = result.vertices[boundary]
    distance_to_border = np.minimum.reduce([border[:, 0], 1 - border[:, 0], border[:, 1], 1 - border[:, 1]])
    np.testing.assert_allclose(distance_to_border, 0.0, atol=1e-9)
    np.testing.assert_allclose(result.vertices[:, 2], 0.0, atol=1e-12)
    for corner in ([0, 0], [1, 0], [1, 1], [0, 1]):
        assert np.isclose(result.vertices[:, :2], corner, atol=1e-9).all(axis=1).any()
    assert np.isclose(trimesh.Trimesh(result.vertices, result.faces, process=False).area, 1.0)
    _assert_manifold(result.faces, len(result.vertices))


def test_edge_and_area_regularizers_even_out_the_mesh():
    vertices, faces = _plane_grid(30, warp=True)

    def spreads(**weights):
        r = coarsen(vertices, faces, 200, **weights)
        mesh = trimesh.Trimesh(r.vertices, r.faces, process=False)
        lengths, areas = mesh.edges_unique_length, mesh.area_faces
        return lengths.std() / lengths.mean(), areas.std() / areas.mean()

    plain_edges, plain_areas = spreads()
    edge_regularized, _ = spreads(edge_weight=1.0)
    _, area_regularized = spreads(area_weight=10.0)
    assert edge_regularized < 0.5 * plain_edges
    assert area_regularized < 0.5 * plain_areas


def test_two_components_are_neither_merged_nor_lost():
    a = trimesh.creation.icosphere(subdivisions=3)
    b = trimesh.creation.icosphere(subdivisions=2, radius=0.5)
    vertices = np.vstack([a.vertices, b.vertices + [3.0, 0, 0]])
    faces = np.vstack([a.faces, b.faces + len(a.vertices)])
    tiny = np.array([[10.0, 0, 0], [10.1, 0, 0], [10.0, 0.1, 0]])  # a lone triangle
    vertices = np.vstack([vertices, tiny])
    faces = np.vstack([faces, [[len(vertices) - 3, len(vertices) - 2, len(vertices) - 1]]])
    result = coarsen(vertices, faces, 60)
    assert len(result.faces) <= 60
    label = _components(result.faces, len(result.vertices))
    assert len(np.unique(label)) == 3
    original_label = np.r_[np.zeros(len(a.vertices)), np.ones(len(b.vertices)), [2, 2, 2]].astype(int)
    for c in range(3):
        assert len(np.unique(label[result.vertex_map[original_label == c]])) == 1
    assert len(np.unique(label[result.vertex_map])) == 3
    coarse_centers = [result.vertices[label == c].mean(axis=0)[0] for c in np.unique(label)]
    assert sorted(np.round(coarse_centers).tolist()) == [0.0, 3.0, 10.0]
    _assert_manifold(result.faces, len(result.vertices))


def test_target_below_topology_fails_with_a_clear_error():
    """How fast these errors come is measured by ``benchmarks/bench_coarsen.py`` (not asserted here)."""
    sphere = trimesh.creation.icosphere(subdivisions=2)
    with pytest.raises(ValueError, match="below what the topology allows"):
        coarsen(sphere.vertices, sphere.faces, 3)
    # a torus cannot shrink below 14 faces under the link condition: no hang, a clear error
    torus = trimesh.creation.torus(1.0, 0.3, major_sections=16, minor_sections=8)
    with pytest.raises(ValueError, match=r"stopped at \d+ faces, target 6: no admissible"):
        coarsen(torus.vertices, torus.faces, 6)


def test_duplicate_vertices_and_degenerate_faces_are_cleaned():
    sphere = trimesh.creation.icosphere(subdivisions=3)
    soup_vertices = sphere.vertices[sphere.faces].reshape(-1, 3)  # every face with its own vertices
    soup_faces = np.arange(len(soup_vertices)).reshape(-1, 3)
    soup_faces = np.vstack([soup_faces, [[0, 0, 1]], soup_faces[:1]])  # a degenerate and a repeated face
    result = coarsen(soup_vertices, soup_faces, 80)
    assert result.info["merged_duplicate_vertices"] == len(soup_vertices) - len(sphere.vertices)
    assert result.info["dropped_degenerate_faces"] == 1
    assert result.info["dropped_duplicate_faces"] == 1
    assert len(result.faces) == 80
    assert _euler(result.faces) == 2
    _assert_manifold(result.faces, len(result.vertices))
    # duplicates of one position map to the same coarse vertex
    first_copy = result.vertex_map[soup_faces[:-2].ravel()]
    _, which = np.unique(soup_vertices, axis=0, return_inverse=True)
    assert all(len(np.unique(first_copy[which.reshape(-1) == k])) == 1 for k in range(0, 640, 37))


def test_zero_area_faces_are_coarsened_away():
    vertices, faces = _plane_grid(8)
    # split one edge with a collinear vertex: a zero-area sliver face
    vertices = np.vstack([vertices, [[0.5 / 8, 0.5 / 8, 0.0]]])  # midpoint of diagonal of cell (0,0)
    extra = len(vertices) - 1
    # cell (0, 0) is faces 0 = (0, 9, 10) and 64 = (0, 10, 1); re-triangulate it around `extra`
    faces = np.vstack([faces[1:64], faces[65:], [[0, 9, extra], [extra, 9, 10], [0, extra, 10], [0, 10, 1]]])
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    assert (mesh.area_faces < 1e-15).sum() == 1 and mesh.is_winding_consistent
    result = coarsen(vertices, faces, 40)
    assert len(result.faces) <= 40
    coarse = trimesh.Trimesh(result.vertices, result.faces, process=False)
    np.testing.assert_allclose(coarse.area, 1.0)
    assert coarse.area_faces.min() > 1e-6


def test_bad_parameters_are_refused():
    sphere = trimesh.creation.icosphere(subdivisions=1)
    with pytest.raises(ValueError, match="positive integer"):
        coarsen(sphere.vertices, sphere.faces, 0)
    with pytest.raises(ValueError, match=">= 0"):
        coarsen(sphere.vertices, sphere.faces, 20, edge_weight=-1.0)
    with pytest.raises(ValueError, match="out of range"):
        coarsen(sphere.vertices, np.array([[0, 1, 99]]), 1)


def test_unused_vertices_map_to_minus_one():
    sphere = trimesh.creation.icosphere(subdivisions=2)
    vertices = np.vstack([sphere.vertices, [[5.0, 5.0, 5.0]]])  # referenced by no face
    result = coarsen(vertices, sphere.faces, 50)
    assert result.vertex_map[-1] == -1
    assert (result.vertex_map[:-1] >= 0).all()
    assert np.abs(result.vertices).max() < 1.5  # the stray point is not in the output


@pytest.mark.shared_data
@pytest.mark.slow
def test_horse_to_115_faces(shared_data):
    data = np.load(shared_data / "gallop" / "irregular" / "horse_gallop.npz")
    vertices, faces = data["vertices"][0].astype(np.float64), data["faces"]
    result = coarsen(vertices, faces, 115)  # its run time: benchmarks/bench_coarsen.py
    assert len(result.faces) == 115
    _assert_manifold(result.faces, len(result.vertices))
    assert len(np.unique(_components(result.faces, len(result.vertices)))) == 1
    assert result.vertex_map.shape == (len(vertices),) and result.vertex_map.min() >= 0
    # the coarse vertices lie close to the horse (unit-diagonal scale: below 2 %)
    import igl

    squared, _, _ = igl.point_mesh_squared_distance(result.vertices, vertices, faces.astype(np.int64))
    diagonal = np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0))
    assert np.sqrt(squared.max()) < 0.02 * diagonal
    # coarse base -> level-4 semi-regular mesh: 115 x 256 faces, every SR property holds
    from meshae.remesh.subdivide import check_semiregular, subdivide

    sr = subdivide(result.vertices, result.faces, 4)
    assert sr.n_faces == 29_440
    assert check_semiregular(sr) == []


def test_without_boundary_quadrics_the_border_erodes():
    vertices, faces = _plane_grid(12)
    kept = coarsen(vertices, faces, 40, edge_weight=1.0, preserve_boundary=True)
    free = coarsen(vertices, faces, 40, edge_weight=1.0, preserve_boundary=False)
    area = lambda r: trimesh.Trimesh(r.vertices, r.faces, process=False).area  # noqa: E731
    assert area(kept) == pytest.approx(1.0, abs=1e-12)
    assert area(free) < 0.95  # flat quadrics alone do not hold the border in place


@pytest.mark.shared_data
@pytest.mark.slow
def test_camel_reference_with_non_manifold_edges_coarsens_to_a_valid_base(shared_data):
    """The camel has 26 non-manifold and 5 boundary edges; the result subdivides to a valid SR mesh."""
    from meshae.remesh.subdivide import check_semiregular, subdivide

    mesh = trimesh.load(
        shared_data / "gallop" / "reference" / "camel" / "camel-gallop-reference.obj",
        process=False,
        maintain_order=True,
    )
    vertices, faces = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    assert (_edge_counts(faces)[1] > 2).sum() == 26
    result = coarsen(vertices, faces, 100)
    assert len(result.faces) == 100
    _, counts = _edge_counts(result.faces)
    assert (counts > 2).sum() == 0  # the input's non-manifold edges are coarsened away
    # one pinched vertex remains (made before the guard starts, as in the thesis, §6.1)
    assert len(nonmanifold_vertices(result.faces, len(result.vertices))) <= 1
    assert len(np.unique(_components(result.faces, len(result.vertices)))) == 1
    sr = subdivide(result.vertices, result.faces, 4)
    assert sr.n_faces == 25_600  # as the authors' camel
    assert check_semiregular(sr) == []


# --------------------------------------------------------------------------- compiled vs reference loop


def _backend_cases() -> dict[str, tuple]:
    """Shapes on which every path of the contraction loop is taken: regularizers (6.2, 6.3) with
    many equal costs, border quadrics, the component, manifold (link condition, §6.1) and fold
    refusals, a non-manifold input edge, repeated faces dropped where no guard applies, clean-up."""
    sphere = trimesh.creation.icosphere(subdivisions=3)
    small = trimesh.creation.icosphere(subdivisions=2, radius=0.5)
    lone = np.array([[10.0, 0, 0], [10.1, 0, 0], [10.0, 0.1, 0]])
    pair = (
        np.vstack([sphere.vertices, small.vertices + [3.0, 0, 0], lone]),
        np.vstack([sphere.faces, small.faces + len(sphere.vertices),
                   [np.arange(3) + len(sphere.vertices) + len(small.vertices)]]),
    )
    soup = sphere.vertices[sphere.faces].reshape(-1, 3)
    grid_vertices, grid_faces = _plane_grid(16)
    holes = np.delete(grid_faces, [40, 41, 100, 101, 200, 201, 300], axis=0)
    fin = (np.vstack([grid_vertices, [[0.5, 0.5, 0.3]]]),
           np.vstack([grid_faces, [[*grid_faces[100][:2], len(grid_vertices)]]]))  # a third face on an edge
    torus = trimesh.creation.torus(1.0, 0.3, major_sections=12, minor_sections=6)
    return {
        "icosphere": (sphere.vertices, sphere.faces, 100, {}),
        "plane, edge regularizer": (*_plane_grid(20), 100, {"edge_weight": 1.0}),
        "warped plane, area regularizer": (*_plane_grid(20, warp=True), 100, {"area_weight": 10.0}),
        "two spheres and a lone triangle": (*pair, 60, {}),
        "triangle soup": (soup, np.arange(len(soup)).reshape(-1, 3), 80, {}),
        "holes, guard from the start": (grid_vertices, holes, 60, {"manifold_guard_faces": 10**6}),
        "non-manifold fin": (*fin, 40, {}),
        "torus, no guard": (torus.vertices, torus.faces, 8, {"manifold_guard_faces": 0}),
        "torus, both regularizers": (torus.vertices, torus.faces, 30, {"edge_weight": 1.0, "area_weight": 1.0}),
    }


def _assert_same_result(reference, compiled) -> None:
    np.testing.assert_array_equal(compiled.faces, reference.faces)
    np.testing.assert_array_equal(compiled.vertices, reference.vertices)
    np.testing.assert_array_equal(compiled.vertex_map, reference.vertex_map)
    assert compiled.collapses == reference.collapses
    assert compiled.info == reference.info


def test_compiled_loop_gives_the_reference_loops_meshes_bit_for_bit():
    """``backend="numba"`` (default) runs the same float operations in the same order as the
    plain-Python reference loop (no fast-math), so the coarse meshes agree exactly, refusal counts
    included; each guard and the repeated-face path are taken in at least one case."""
    taken = dict.fromkeys(["rejected_component", "rejected_manifold", "rejected_normal_flip"], 0)
    extra_faces_dropped = False
    for name, (vertices, faces, target, options) in _backend_cases().items():
        reference = coarsen(vertices, faces, target, backend="python", **options)
        compiled = coarsen(vertices, faces, target, **options)
        try:
            _assert_same_result(reference, compiled)
        except AssertionError as error:
            raise AssertionError(f"{name}: the backends differ") from error
        for reason in taken:
            taken[reason] += compiled.info[reason]
        if name == "torus, no guard":  # closed manifold: 2 faces per contraction unless repeats are dropped
            extra_faces_dropped = len(faces) - len(compiled.faces) > 2 * compiled.collapses
    assert all(count > 0 for count in taken.values()), taken
    assert extra_faces_dropped


def test_both_loops_refuse_an_unreachable_target_alike():
    torus = trimesh.creation.torus(1.0, 0.3, major_sections=16, minor_sections=8)
    messages = []
    for backend in ("python", "numba"):
        with pytest.raises(ValueError, match=r"stopped at \d+ faces, target 6: no admissible") as caught:
            coarsen(torus.vertices, torus.faces, 6, backend=backend)
        messages.append(str(caught.value))
    assert messages[0] == messages[1]


def test_unknown_backend_is_refused():
    sphere = trimesh.creation.icosphere(subdivisions=1)
    with pytest.raises(ValueError, match="backend"):
        coarsen(sphere.vertices, sphere.faces, 20, backend="fortran")


def test_compiled_code_is_cached_in_the_repository():
    """numba's on-disk cache lies under ``data/cache/numba`` of the repository (git-ignored) unless
    ``NUMBA_CACHE_DIR`` says otherwise, never in a home folder; ``MESHAE_CACHE`` (data caches, a
    fresh folder per test session) does not move it, or every session would compile anew."""
    import os
    import subprocess
    import sys

    from meshae.paths import project_root

    environment = {key: value for key, value in os.environ.items() if key != "NUMBA_CACHE_DIR"}
    probe = "import numba; from meshae.remesh import _coarsen_kernels; print(numba.config.CACHE_DIR)"
    printed = subprocess.run(
        [sys.executable, "-c", probe], env=environment, capture_output=True, text=True, check=True
    ).stdout.strip()
    assert printed == str(project_root() / "data" / "cache" / "numba")


@pytest.mark.shared_data
@pytest.mark.slow
def test_compiled_loop_equals_the_reference_loop_on_the_horse(shared_data):
    data = np.load(shared_data / "gallop" / "irregular" / "horse_gallop.npz")
    vertices, faces = data["vertices"][0].astype(np.float64), data["faces"]
    for options in ({}, {"edge_weight": 1.0, "area_weight": 1.0}):
        reference = coarsen(vertices, faces, 115, backend="python", **options)
        _assert_same_result(reference, coarsen(vertices, faces, 115, **options))
