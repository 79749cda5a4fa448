"""Laplace operators of §2.3.1 on known graphs and meshes."""

from __future__ import annotations

import numpy as np
import pytest

from geometry_meshes import load_npz_frame, two_tetrahedra_sharing_an_edge, unit_sphere
from meshae.errors import MeshDataError
from meshae.geometry.laplacian import laplacian


def tetrahedron_mesh():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    return vertices, faces


def test_combinatorial_laplacian_of_two_triangles():
    # square 0-1-2-3 split by diagonal 0-2: degrees 3, 2, 3, 2
    vertices = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0.0]])
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    L, M = laplacian(vertices, faces, kind="combinatorial")
    expected = np.array([[3, -1, -1, -1], [-1, 2, -1, 0], [-1, -1, 3, -1], [-1, 0, -1, 2]], dtype=float)
    assert np.array_equal(L.toarray(), expected)
    assert np.array_equal(M.toarray(), np.eye(4))


def test_complete_graph_spectra():
    vertices, faces = tetrahedron_mesh()  # the graph K4
    L, _ = laplacian((vertices, faces), kind="combinatorial")
    assert np.allclose(np.linalg.eigvalsh(L.toarray()), [0, 4, 4, 4])
    LN, _ = laplacian(vertices, faces, kind="normalized")
    assert np.allclose(np.linalg.eigvalsh(LN.toarray()), [0, 4 / 3, 4 / 3, 4 / 3])


def test_normalized_laplacian_spectrum_in_zero_two():
    sphere = unit_sphere(2)
    LN, _ = laplacian(sphere, kind="normalized")
    evals = np.linalg.eigvalsh(LN.toarray())
    assert evals.min() > -1e-12 and evals.max() <= 2.0 + 1e-12
    assert abs(evals[0]) < 1e-12 and evals[1] > 1e-3  # connected: one zero


@pytest.mark.parametrize("kind", ["robust", "cotan"])
def test_laplace_beltrami_is_symmetric_psd_with_area_mass(kind):
    sphere = unit_sphere(3)
    L, M = laplacian(sphere, kind=kind)
    assert abs(L - L.T).max() < 1e-12
    assert np.abs(L @ np.ones(sphere.n_vertices)).max() < 1e-10  # constants in the kernel
    assert np.all(L.diagonal() > 0)
    assert np.isclose(M.diagonal().sum(), 4 * np.pi, rtol=1e-2)  # total area of the unit sphere
    assert (M - scipy_diag(M)).nnz == 0  # lumped
    # Dirichlet energy of z on the unit sphere: int |grad z|^2 = 8 pi / 3
    z = sphere.vertices[:, 2]
    assert np.isclose(z @ (L @ z), 8 * np.pi / 3, rtol=1e-2)


def scipy_diag(matrix):
    import scipy.sparse as sp

    return sp.diags(matrix.diagonal())


def test_robust_handles_nonmanifold_cotan_refuses_degenerate():
    mesh = two_tetrahedra_sharing_an_edge()
    L, M = laplacian(mesh, kind="robust")
    assert np.isfinite(L.data).all() and np.all(M.diagonal() > 0)
    vertices = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0.0]])
    faces = np.array([[0, 1, 2], [0, 1, 3]])  # face 0 has zero area
    with pytest.raises(MeshDataError, match="robust"):
        laplacian(vertices, faces, kind="cotan")
    L, _ = laplacian(vertices, faces, kind="robust")
    assert np.isfinite(L.data).all()


def test_bad_arguments():
    vertices, faces = tetrahedron_mesh()
    with pytest.raises(ValueError, match="unknown Laplacian kind"):
        laplacian(vertices, faces, kind="spectral")
    with pytest.raises(ValueError, match="faces are required"):
        laplacian(vertices)


@pytest.mark.shared_data
def test_robust_laplacian_on_semiregular_frame_with_zero_area_faces(shared_data):
    mesh = load_npz_frame(shared_data / "gallop/semiregular/horse_gallop_r4.npz")
    L, M = laplacian(mesh, kind="robust")
    assert np.isfinite(L.data).all() and np.all(M.diagonal() > 0)
    assert abs(L - L.T).max() < 1e-12
