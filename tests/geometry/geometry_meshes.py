"""Small meshes with known topology and geometry, shared by the geometry-core tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

from meshae.geometry.mesh import Mesh


def unit_sphere(subdivisions: int = 4) -> Mesh:
    """Icosphere of radius 1 (subdivisions=4: 2,562 V / 5,120 F)."""
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions, radius=1.0)
    return Mesh(np.asarray(sphere.vertices), np.asarray(sphere.faces), name=f"icosphere{subdivisions}")


def cube() -> Mesh:
    """Closed triangulated cube: 8 V, 18 E, 12 F, chi = 2."""
    box = trimesh.creation.box()
    return Mesh(np.asarray(box.vertices), np.asarray(box.faces), name="cube")


def open_cylinder(sections: int = 16, rings: int = 5) -> Mesh:
    """Tube without caps: ``rings`` circles of ``sections`` vertices; two boundary loops."""
    angle = 2 * np.pi * np.arange(sections) / sections
    height = np.linspace(0.0, 1.0, rings)
    ring, step = np.meshgrid(np.arange(rings - 1), np.arange(sections), indexing="ij")
    a = ring * sections + step
    b = ring * sections + (step + 1) % sections
    c = a + sections
    d = b + sections
    faces = np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)])
    vertices = np.stack(
        [np.tile(np.cos(angle), rings), np.tile(np.sin(angle), rings), np.repeat(height, sections)], axis=1
    )
    return Mesh(vertices, faces, name="open_cylinder")


def tetrahedron_faces(a: int, b: int, c: int, d: int) -> np.ndarray:
    return np.array([[a, c, b], [a, b, d], [a, d, c], [b, c, d]])


def two_tetrahedra_sharing_an_edge() -> Mesh:
    """Edge (0, 1) has four faces: one non-manifold edge."""
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0, -1, 0], [0, 0, -1.0]])
    faces = np.concatenate([tetrahedron_faces(0, 1, 2, 3), tetrahedron_faces(0, 1, 4, 5)])
    return Mesh(vertices, faces, name="two_tets_edge")


def two_cones_touching_at_a_vertex() -> Mesh:
    """Two closed cones (tetrahedra) whose apices are the same vertex 0: one non-manifold vertex."""
    vertices = np.array(
        [[0, 0, 0], [1, 0, 1], [-1, 0, 1], [0, 1, 1], [1, 0, -1], [-1, 0, -1], [0, 1, -1.0]]
    )
    faces = np.concatenate([tetrahedron_faces(0, 1, 2, 3), tetrahedron_faces(0, 4, 5, 6)])
    return Mesh(vertices, faces, name="two_cones")


def two_disjoint_spheres(subdivisions: int = 3) -> Mesh:
    """Two unit spheres 3 apart: two components."""
    sphere = unit_sphere(subdivisions)
    n = sphere.n_vertices
    vertices = np.concatenate([sphere.vertices, sphere.vertices + [3.0, 0.0, 0.0]])
    faces = np.concatenate([sphere.faces, sphere.faces + n])
    return Mesh(vertices, faces, name="two_spheres")


def load_obj(path: Path) -> Mesh:
    loaded = trimesh.load(path, process=False, maintain_order=True, force="mesh")
    return Mesh(np.asarray(loaded.vertices), np.asarray(loaded.faces), name=path.stem, source=str(path))


def load_npz_frame(path: Path, frame: int = 0) -> Mesh:
    with np.load(path, allow_pickle=False) as data:
        return Mesh(data["vertices"][frame], data["faces"], name=path.stem, source=str(path))
