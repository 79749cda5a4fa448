"""Tests for the 1-to-4 midpoint subdivision and its hierarchy (§6.2, eq. 2.2)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from meshae.remesh.subdivide import (
    SemiRegularMesh,
    check_semiregular,
    grid_faces,
    grid_index,
    grid_points,
    subdivide,
)

TRIANGLE_V = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.5, 1.5, 0.3]])
TRIANGLE_F = np.array([[0, 1, 2]])
SQUARE_V = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]])
SQUARE_F = np.array([[0, 1, 2], [0, 2, 3]])


def _valence(faces: np.ndarray, n: int) -> np.ndarray:
    edges = np.unique(np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)
    return np.bincount(edges.ravel(), minlength=n)


def _euler(vertices_count: int, faces: np.ndarray) -> int:
    edges = np.unique(np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)
    return vertices_count - len(edges) + len(faces)


def test_grid_index_matches_row_major_points():
    for n in (1, 2, 5, 16):
        ij = grid_points(n)
        assert len(ij) == (n + 1) * (n + 2) // 2
        np.testing.assert_array_equal(grid_index(ij[:, 0], ij[:, 1], n), np.arange(len(ij)))
        assert grid_faces(n).shape == (n * n, 3)


def test_single_triangle_level4_is_the_barycentric_grid():
    sr = subdivide(TRIANGLE_V, TRIANGLE_F, 4)
    assert sr.n_vertices == 153 and sr.n_faces == 256 and sr.patch_size == 153
    assert sorted(sr.patch_vertices[0].tolist()) == list(range(153))
    ij = grid_points(16)
    bary = np.column_stack([1 - ij.sum(axis=1) / 16, ij[:, 0] / 16, ij[:, 1] / 16])
    np.testing.assert_allclose(sr.vertices[sr.patch_vertices[0]], bary @ TRIANGLE_V, atol=1e-14)
    # corners in base-face order
    assert sr.patch_vertices[0, [0, 152, 16]].tolist() == [0, 1, 2]
    # every face oriented like the base face: all normals point the same way
    normal = np.cross(TRIANGLE_V[1] - TRIANGLE_V[0], TRIANGLE_V[2] - TRIANGLE_V[0])
    tri = sr.vertices[sr.faces]
    face_normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    np.testing.assert_allclose(face_normals @ normal / np.linalg.norm(normal) ** 2, 1 / 256, rtol=1e-10)
    # level of each vertex: 3 base, then 3, 9, 30, 108 new ones
    assert np.bincount(sr.vertex_level).tolist() == [3, 3, 9, 30, 108]
    assert check_semiregular(sr) == []


def test_icosahedron_level3_valence_and_euler():
    ico = trimesh.creation.icosahedron()
    sr = subdivide(ico.vertices, ico.faces, 3)
    assert sr.n_faces == 20 * 64
    assert sr.n_vertices == 10 * 4**3 + 2
    valence = _valence(sr.faces, sr.n_vertices)
    assert (valence[:12] == 5).all()
    assert (valence[12:] == 6).all()
    assert _euler(sr.n_vertices, sr.faces) == 2
    mesh = trimesh.Trimesh(sr.vertices, sr.faces, process=False)
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert np.array_equal(np.bincount(sr.face_base), np.full(20, 64))
    assert check_semiregular(sr) == []


def test_open_square_boundary_vertices_are_exempt():
    sr = subdivide(SQUARE_V, SQUARE_F, 2)
    assert sr.n_faces == 2 * 16
    assert check_semiregular(sr) == []
    valence = _valence(sr.faces, sr.n_vertices)
    on_border = (
        np.isclose(sr.vertices[:, 0], 0) | np.isclose(sr.vertices[:, 0], 1)
        | np.isclose(sr.vertices[:, 1], 0) | np.isclose(sr.vertices[:, 1], 1)
    )
    new = sr.vertex_level > 0
    assert (valence[new & ~on_border] == 6).all()
    assert (valence[new & on_border] == 4).all()  # boundary midpoints have 4 neighbours
    assert (new & on_border).sum() == 4 * 3  # 3 new vertices on each of the 4 sides
    # the diagonal is shared: 5 vertices, not 10
    assert sr.n_vertices == 2 * 15 - 5


def test_refine_equals_direct_subdivision():
    ico = trimesh.creation.icosahedron()
    refined = subdivide(ico.vertices, ico.faces, 3).refine()
    direct = subdivide(ico.vertices, ico.faces, 4)
    np.testing.assert_array_equal(refined.faces, direct.faces)
    np.testing.assert_array_equal(refined.patch_vertices, direct.patch_vertices)
    np.testing.assert_array_equal(refined.vertices, direct.vertices)
    np.testing.assert_array_equal(refined.vertex_level, direct.vertex_level)


def test_refine_uses_current_positions():
    sr = subdivide(TRIANGLE_V, TRIANGLE_F, 1)
    moved = sr.vertices.copy()
    moved[3:] += np.array([0.0, 0.0, 1.0])  # lift the three level-1 vertices
    fine = sr.with_vertices(moved).refine()
    # the midpoint between two lifted vertices stays lifted; between a base and a lifted: half
    new = fine.vertices[fine.vertex_level == 2]
    lift = new[:, 2] - 0.2 * new[:, 1]  # height above the base triangle's plane z = 0.2 y
    assert sorted(np.round(lift, 12).tolist()) == [0.5] * 6 + [1.0] * 3


def test_shared_edges_use_the_same_vertices_in_reverse_order():
    sr = subdivide(SQUARE_V, SQUARE_F, 3)
    n = sr.grid_size
    # patch 0 = (0,1,2): side c2->c0 is the diagonal 2->0; patch 1 = (0,2,3): side c0->c1 is 0->2
    k = np.arange(n + 1)
    side_p0 = sr.patch_vertices[0, grid_index(0, n - k, n)]  # from c2=2 to c0=0
    side_p1 = sr.patch_vertices[1, grid_index(k, 0, n)]  # from c0=0 to c1=2
    np.testing.assert_array_equal(side_p0, side_p1[::-1])
    assert len(np.intersect1d(sr.patch_vertices[0], sr.patch_vertices[1])) == n + 1


def test_checker_reports_broken_meshes():
    ico = trimesh.creation.icosahedron()
    sr = subdivide(ico.vertices, ico.faces, 2)
    assert check_semiregular(sr) == []
    removed = SemiRegularMesh(**{**sr.__dict__, "faces": sr.faces[1:], "face_base": sr.face_base[1:]})
    problems = check_semiregular(removed)
    assert any("face count" in p for p in problems)
    assert any("do not match the patch grids" in p for p in problems)

    # duplicate the shared vertex of one patch side: neighbours disagree, valence breaks
    table = sr.patch_vertices.copy()
    faces = sr.faces.copy()
    mid = table[0, grid_index(1, 0, sr.grid_size)]
    extra = sr.n_vertices
    table[0][table[0] == mid] = extra
    faces[(sr.face_base == 0)[:, None] & (faces == mid)] = extra
    split = SemiRegularMesh(
        **{
            **sr.__dict__,
            "vertices": np.vstack([sr.vertices, sr.vertices[mid]]),
            "vertex_level": np.append(sr.vertex_level, 1),
            "patch_vertices": table,
            "faces": faces,
        }
    )
    problems = check_semiregular(split)
    assert any("shared base edge" in p for p in problems)

    swapped = SemiRegularMesh(**{**sr.__dict__, "patch_vertices": sr.patch_vertices[:, ::-1].copy()})
    assert any("corners" in p for p in check_semiregular(swapped))


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="repeat a vertex"):
        subdivide(TRIANGLE_V, np.array([[0, 1, 1]]), 2)
    with pytest.raises(ValueError, match="non-negative"):
        subdivide(TRIANGLE_V, TRIANGLE_F, -1)
    with pytest.raises(ValueError, match="out of range"):
        subdivide(TRIANGLE_V, np.array([[0, 1, 5]]), 1)
    sr = subdivide(TRIANGLE_V, TRIANGLE_F, 1)
    with pytest.raises(ValueError, match="shape"):
        sr.with_vertices(np.zeros((3, 3)))


def _load_obj(path):
    mesh = trimesh.load(path, process=False, maintain_order=True)
    return np.asarray(mesh.vertices), np.asarray(mesh.faces)


def _match_by_propagation(ours: np.ndarray, theirs: np.ndarray, seed: dict[int, int]) -> dict | None:
    """Extend a vertex map over oriented faces from one seed edge; None if inconsistent."""
    theirs_next = {}
    for f in theirs.tolist():
        for k in range(3):
            theirs_next[(f[k], f[(k + 1) % 3])] = f[(k + 2) % 3]
    ours_next = {}
    for f in ours.tolist():
        for k in range(3):
            ours_next[(f[k], f[(k + 1) % 3])] = f[(k + 2) % 3]
    mapping = dict(seed)
    a0, b0 = seed
    stack, seen = [(a0, b0), (b0, a0)], set()
    while stack:
        a, b = stack.pop()
        if (a, b) in seen or (a, b) not in ours_next:
            continue
        seen.add((a, b))
        c = ours_next[(a, b)]
        target = theirs_next.get((mapping[a], mapping[b]))
        if target is None or mapping.setdefault(c, target) != target:
            return None
        stack += [(b, c), (c, a), (b, a), (c, b), (a, c)]
    return mapping


@pytest.mark.shared_data
@pytest.mark.parametrize("animal, base_faces", [("horse", 115), ("camel", 100), ("elephant", 120)])
def test_authors_semiregular_face_counts(shared_data, animal, base_faces):
    folder = shared_data / "gallop" / "semiregular" / animal
    bv, bf = _load_obj(folder / f"mesh_{animal}_remesh_exp_r4_coarsenfinal.obj")
    _, tf = _load_obj(folder / f"{animal}_remesh_exp_r4_coarsenfinal_refinelevel_4.obj")
    assert len(bf) == base_faces
    assert len(tf) == 256 * base_faces
    sr = subdivide(bv, bf, 4)
    assert sr.n_faces == len(tf)
    assert check_semiregular(sr) == []


@pytest.mark.shared_data
def test_our_subdivision_reproduces_the_horse_template(shared_data):
    """Same oriented face set as the authors' level-4 template, up to vertex relabelling."""
    folder = shared_data / "gallop" / "semiregular" / "horse"
    bv, bf = _load_obj(folder / "mesh_horse_remesh_exp_r4_coarsenfinal.obj")
    tv, tf = _load_obj(folder / "horse_remesh_exp_r4_coarsenfinal_refinelevel_4.obj")
    sr = subdivide(bv, bf, 4)
    assert sr.n_vertices == len(tv)
    corner = int(bf[0, 0])
    ours_next = int(sr.patch_vertices[0, grid_index(1, 0, sr.grid_size)])
    candidates = sorted(set(tf[(tf == corner).any(axis=1)].ravel().tolist()) - {corner})
    matches = []
    for candidate in candidates:
        mapping = _match_by_propagation(sr.faces, tf, {corner: corner, ours_next: candidate})
        if mapping is not None and len(mapping) == sr.n_vertices:
            matches.append(np.array([mapping[i] for i in range(sr.n_vertices)]))
    assert len(matches) == 1
    relabel = matches[0]
    assert len(np.unique(relabel)) == sr.n_vertices
    np.testing.assert_array_equal(relabel[: len(bv)], np.arange(len(bv)))  # base vertices first

    def canonical(faces):
        shift = np.argmin(faces, axis=1)
        return np.unique(np.take_along_axis(faces, (shift[:, None] + np.arange(3)) % 3, axis=1), axis=0)

    np.testing.assert_array_equal(canonical(relabel[sr.faces]), canonical(tf))


def test_non_manifold_base_edge_is_shared_by_all_its_patches():
    # three triangles on the edge (0, 1): a non-manifold base edge, as in the camel
    vertices = np.array([[0.0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -1, 0], [0.5, 0, 1]])
    faces = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    sr = subdivide(vertices, faces, 2)
    assert check_semiregular(sr) == []
    n = sr.grid_size
    k = np.arange(n + 1)
    along = [sr.patch_vertices[p, grid_index(k, 0, n)] for p in range(3)]  # c0 -> c1 of each patch
    np.testing.assert_array_equal(along[0], along[2])
    np.testing.assert_array_equal(along[0], along[1][::-1])  # patch 1 runs 1 -> 0
    assert sr.n_vertices == 5 + 3 * 12 - 2 * 3  # 3 interior+side vertices shared on the common edge
    assert sr.patch_faces().shape == (3, 16, 3)
