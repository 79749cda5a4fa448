"""Shape regularizers for fitting a semi-regular mesh, §6.2.2, eqs. (6.10)–(6.13).

Small pure torch functions of the vertex positions and a precomputed :class:`MeshTopology`
(edges, interior face pairs), in the style of PyTorch3D's mesh losses (own code: PyTorch3D is
not a dependency of this project and its losses need its ``Meshes`` structure). Everything is
differentiable with respect to the vertices; the topology is built once per connectivity with
numpy (:func:`mesh_topology`) because it does not change while the vertices are optimized.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from meshae.geometry.mesh import triangle_cross
from meshae.geometry.topology import edge_incidence

__all__ = [
    "MeshTopology",
    "mesh_topology",
    "edge_length_loss",
    "laplacian_loss",
    "uniform_laplacian",
    "normal_consistency_loss",
    "face_normals",
]


@dataclass(frozen=True)
class MeshTopology:
    """Connectivity tables a regularizer needs, as torch index tensors on one device.

    Attributes:
        faces: ``(m, 3)`` long.
        edges: ``(E, 2)`` long, unique undirected edges.
        face_pairs: ``(P, 2)`` long, the two faces of every interior edge (an edge with exactly
            two incident faces; boundary and non-manifold edges are left out, as (6.13) sums
            over interior edges only).
        degree: ``(n,)`` number of one-ring neighbours ``|N_1(v_i)|`` (0 for unreferenced vertices).
        n_vertices: ``n``.
    """

    faces: torch.Tensor
    edges: torch.Tensor
    face_pairs: torch.Tensor
    degree: torch.Tensor
    n_vertices: int

    def to(self, device: torch.device | str) -> "MeshTopology":
        return MeshTopology(
            self.faces.to(device), self.edges.to(device), self.face_pairs.to(device),
            self.degree.to(device), self.n_vertices,
        )


def mesh_topology(faces: np.ndarray, n_vertices: int, device: torch.device | str = "cpu") -> MeshTopology:
    """Build the :class:`MeshTopology` of a face array (vectorized numpy, once per connectivity)."""
    faces = np.asarray(faces, dtype=np.int64)
    incidence = edge_incidence(faces)
    # face id of every face-edge slot, grouped by edge: edges used by exactly two faces give a pair
    slots = incidence.face_edges.reshape(-1)
    face_of_slot = np.repeat(np.arange(len(faces)), 3)
    valid = slots >= 0
    order = np.argsort(slots[valid], kind="stable")
    sorted_edges = slots[valid][order]
    sorted_faces = face_of_slot[valid][order]
    starts = np.searchsorted(sorted_edges, np.flatnonzero(incidence.face_counts == 2))
    face_pairs = np.stack([sorted_faces[starts], sorted_faces[starts + 1]], axis=1)
    degree = np.bincount(incidence.edges.reshape(-1), minlength=n_vertices)
    as_long = lambda a: torch.as_tensor(np.ascontiguousarray(a), dtype=torch.long, device=device)  # noqa: E731
    return MeshTopology(
        faces=as_long(faces), edges=as_long(incidence.edges), face_pairs=as_long(face_pairs.reshape(-1, 2)),
        degree=as_long(degree), n_vertices=int(n_vertices),
    )


def edge_length_loss(vertices: torch.Tensor, topology: MeshTopology, target_length: float = 0.0) -> torch.Tensor:
    """Edge-length regularizer, eq. (6.10): ``r_E = 1/|E| Σ_e (||e||_2 - L)²``.

    With the default target ``L = 0`` this is exactly (6.10), ``1/|E| Σ_e ||e||²``, which
    pulls all edges equally short (a membrane energy) and so evens out their lengths; a positive
    ``L`` penalizes the deviation from a target length instead (PyTorch3D's variant).
    """
    edge_vectors = vertices[topology.edges[:, 1]] - vertices[topology.edges[:, 0]]
    if target_length == 0.0:
        return (edge_vectors**2).sum(-1).mean()
    return ((edge_vectors.norm(dim=-1) - target_length) ** 2).mean()


def uniform_laplacian(vertices: torch.Tensor, topology: MeshTopology) -> torch.Tensor:
    """``(L_C V)_i = Σ_{w ∈ N_1(v_i)} (w - v_i) / |N_1(v_i)|``, eq. (6.12), for all vertices: ``(n, 3)``.

    The combinatorial graph Laplacian (Definition 2) divided by the vertex degree: the vector
    from a vertex to the centroid of its one-ring. Isolated vertices get 0.
    """
    first, second = topology.edges[:, 0], topology.edges[:, 1]
    neighbour_sum = torch.zeros_like(vertices)
    neighbour_sum = neighbour_sum.index_add(0, first, vertices[second]).index_add(0, second, vertices[first])
    degree = topology.degree.to(vertices.dtype).clamp(min=1.0)[:, None]
    laplacian = neighbour_sum / degree - vertices
    return torch.where(topology.degree[:, None] > 0, laplacian, torch.zeros_like(laplacian))


def laplacian_loss(vertices: torch.Tensor, topology: MeshTopology) -> torch.Tensor:
    """Laplacian smoothing, eq. (6.11): ``r_L = 1/n Σ_i ||(L_C V)_i||²`` with (6.12)'s uniform Laplacian."""
    return (uniform_laplacian(vertices, topology) ** 2).sum(-1).mean()


def face_normals(vertices: torch.Tensor, faces: torch.Tensor, eps: float = 1e-12) -> torch.Tensor:
    """Unit face normals ``(m, 3)`` (right-hand rule over the face's vertex order)."""
    normals = triangle_cross(vertices[faces])  # twice the face area in length
    return normals / normals.norm(dim=-1, keepdim=True).clamp(min=eps)


def normal_consistency_loss(vertices: torch.Tensor, topology: MeshTopology) -> torch.Tensor:
    """Normal consistency, eq. (6.13): ``r_N = 1/|E_int| Σ_{e ∈ E_int} 1 - cos(n_{e,0}, n_{e,1})``.

    ``n_{e,0}``, ``n_{e,1}`` are the unit normals of the two faces of interior edge ``e``
    (consistently oriented faces assumed, as a subdivided base mesh is). 0 for a plane, 2 for
    a fully folded pair. A mesh without interior edges gives 0.
    """
    if topology.face_pairs.shape[0] == 0:
        return vertices.sum() * 0.0
    normals = face_normals(vertices, topology.faces)
    cosine = (normals[topology.face_pairs[:, 0]] * normals[topology.face_pairs[:, 1]]).sum(-1)
    return (1.0 - cosine).mean()
