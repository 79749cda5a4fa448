"""The SubdivNet autoencoder: the CoSMA layout with SubdivNet's face convolutions [HLG+22] (§8.5, Table 8.11).

A per-connectivity baseline on the *semi-regular* (SR) mesh of the remesher (§8.1): the whole
level-``rl`` SR mesh of one connectivity, whose faces carry the features. Each face starts with
the coordinates of its three vertices (9 values, in the face's vertex order); the decoder returns
9 values per face again, which are averaged onto the vertices (each vertex the mean of its copies
in the faces around it) to give ``(B, n, 3)``. With the thesis's channels (FAUST: 100 base faces,
``rl = 4``, 25,600 faces; features ``(•, C, faces)``)::

    encoder                                        decoder
    input       (•, 9, 25600)         0            FC, ReLU        (•, 6, 1600)    9,840,000
    SubdivConv  (•, 16, 25600)      592            SubdivUnpool    (•, 6, 6400)            0
    SubdivPool  (•, 16, 6400)         0            SubdivConv      (•, 32, 6400)         800
    SubdivConv  (•, 6, 6400)        390            SubdivUnpool    (•, 32, 25600)          0
    SubdivPool  (•, 6, 1600)          0            SubdivConv      (•, 16, 25600)      2,064
    FC          (•, 1024)     9,831,424            SubdivConv      (•, 9, 25600)         585

Every convolution is SubdivNet's ``MeshConv`` with kernel size 3, stride 1, dilation 1
(:class:`SubdivConv`): for face ``i`` with edge-adjacent faces ``j_0, j_1, j_2`` (neighbour ``k``
across the face's edge ``(v_k, v_{k+1})``) the four terms of eq. (2) of [HLG+22]

    e_i,   Σ_k e_{j_k},   Σ_k |e_{j_{k+1}} - e_{j_k}|,   Σ_k |e_i - e_{j_k}|

are stacked and mixed by a ``(1, 4)`` convolution with bias, as ``subdivnet/mesh_ops.py`` does:
``4 C_in C_out + C_out`` parameters — Table 8.11's 592, 390, 800, 2,064 and 585. (With three
neighbours the terms are invariant to the order of the ring, so the ordering only has to be
consistent, not oriented.) Pooling merges the four children of a 1-to-4 subdivision into their
parent face (mean; SubdivNet's ``MeshPool('mean')``), unpooling copies the parent's feature to
its four children (``MeshUnpool('nearest')``). The FC layers have biases.

**Parameter count.** Convolutions: ``4 C_in C_out + C_out`` each, 4,431 with the channels
above; FC layers: ``2 · c_L F_L · hr + hr + c_L F_L`` with ``c_L = 6`` channels on the
``F_L = nb · 4**(rl - L)`` faces of the coarsest level (``L = 2`` poolings). So the count
depends on the mesh only through its number of base faces ``nb`` (and ``rl``): 100 base faces at
``rl = 4`` (``F_L = 1600``) and ``hr = 1024`` give **19,675,855**, Table 8.1's / Table 8.11's count
exactly (``tests/models/test_subdivnet.py`` asserts it). At ``rl = 4`` and ``hr = 1024`` an SR mesh
with ``nb`` base faces has ``5,455 + 196,704 nb`` parameters (:func:`subdivnet_parameter_count`).
Nearly all of them sit in the two FC layers, as in the thesis.

Where the thesis leaves things open, or we differ:

* The face ordering that SubdivNet's pooling needs (the four children of a parent consecutive,
  as its MAPS remesher writes them) is derived here from the patch table of the SR hierarchy
  (:func:`subdivision_levels`): faces are patch-major grid triangles (:mod:`meshae.remesh.subdivide`),
  the child → parent map comes from the grid template, and the faces of every level are reordered
  so that the children of parent ``q`` are faces ``4q .. 4q+3``. The model's own face order is
  internal; inputs and outputs are per SR vertex.
* Boundary faces (open SR meshes, e.g. BEAMS components) have fewer than three edge neighbours;
  the missing ones are padded by the face itself (SubdivNet's meshes are closed; its code fills
  missing neighbours with zeros).
* "All SubdivNet convolutions ... are followed by ReLU activations" (§8.5): all but the last.
  The last convolution outputs coordinates of a zero-mean mesh, which a ReLU would clip at zero;
  CoSMA (Table 5.1, :mod:`meshae.models.cosma`) ends without activation too. As in the spatial
  CoSMA (ReLU networks), the decoder's FC is followed by a ReLU, the code is not.
* Whole-mesh standardization (zero mean, unit standard deviation, §8.1) as the other baselines.
* No batch normalization (SubdivNet's classification networks use it; Table 8.11 has none).
* PyTorch's default initialization (Jittor's ``Conv2d`` / ``Linear`` defaults are the same
  Kaiming-uniform scheme).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from meshae.models.base import ConnectivityInfo, register_model
from meshae.models.fc_ae import StandardizedMeshAutoencoder
from meshae.remesh.subdivide import grid_faces, grid_index, grid_points

__all__ = ["SubdivNetAutoencoder", "SubdivConv", "subdivision_levels", "face_neighbors", "child_parent_template",
           "subdivnet_parameter_count"]


# ----------------------------------------------------------------------------- hierarchy (numpy)


def child_parent_template(n: int) -> np.ndarray:
    """``(n*n,)`` for the grid template :func:`grid_faces` with ``n`` (even) intervals: the index
    of the triangle of the ``n/2``-grid template that contains each triangle."""
    if n < 2 or n % 2:
        raise ValueError(f"child_parent_template: the grid must have an even number of intervals, got {n}")
    m = n // 2
    fine = grid_faces(n)
    centroid = grid_points(n)[fine].mean(axis=1) / 2.0  # in coarse grid coordinates
    a, b = np.floor(centroid[:, 0]).astype(np.int64), np.floor(centroid[:, 1]).astype(np.int64)
    down = (centroid[:, 0] - a) + (centroid[:, 1] - b) > 1.0
    coarse_points = grid_points(m)
    i, j = coarse_points[:, 0], coarse_points[:, 1]
    lookup = -np.ones((2, m + 1, m + 1), dtype=np.int64)
    up_mask, down_mask = (i + j) <= m - 1, (i + j) <= m - 2
    n_up = int(up_mask.sum())
    lookup[0, i[up_mask], j[up_mask]] = np.arange(n_up)
    lookup[1, i[down_mask], j[down_mask]] = n_up + np.arange(int(down_mask.sum()))
    parent = lookup[down.astype(np.int64), a, b]
    if (parent < 0).any() or np.bincount(parent, minlength=m * m).tolist() != [4] * (m * m):
        raise AssertionError("child_parent_template: every coarse triangle must have four children")
    return parent


def face_neighbors(faces: np.ndarray) -> np.ndarray:
    """``(F, 3)``: the face across edge ``(v_k, v_{k+1})`` of every face, the face itself on a boundary edge.

    Raises:
        ValueError: an edge shared by more than two faces (non-manifold).
    """
    faces = np.asarray(faces, dtype=np.int64)
    n_faces = len(faces)
    edges = np.sort(np.stack([faces, np.roll(faces, -1, axis=1)], axis=2).reshape(-1, 2), axis=1)
    keys = edges[:, 0] * (int(faces.max()) + 1) + edges[:, 1]
    order = np.argsort(keys, kind="stable")
    sorted_keys = keys[order]
    counts = np.diff(np.flatnonzero(np.diff(np.r_[-1, sorted_keys, -1]) != 0))  # run lengths
    if (counts > 2).any():
        raise ValueError(f"face_neighbors: {int((counts > 2).sum())} edges are shared by more than two faces")
    neighbors = np.repeat(np.arange(n_faces), 3)  # boundary: the face itself
    pair = np.flatnonzero(sorted_keys[1:] == sorted_keys[:-1])
    first, second = order[pair], order[pair + 1]
    neighbors[first], neighbors[second] = second // 3, first // 3
    return neighbors.reshape(n_faces, 3)


def subdivision_levels(patch_vertices: np.ndarray, level: int, n_levels: int) -> list[np.ndarray]:
    """The faces of the SR mesh and of ``n_levels`` coarser levels of its hierarchy, finest first.

    Entry ``k`` holds the ``(nb · 4**(level - k), 3)`` faces of level ``level - k`` in SR vertex
    indices (a coarse level uses the SR vertices at its grid points), ordered so that the four
    children of face ``q`` of entry ``k + 1`` are faces ``4q .. 4q+3`` of entry ``k``. The coarsest
    level is patch-major (face ``p · N**2 + t`` = triangle ``t`` of patch ``p``'s grid template).
    """
    patch_vertices = np.asarray(patch_vertices, dtype=np.int64)
    level, n_levels = int(level), int(n_levels)
    if n_levels > level:
        raise ValueError(f"an SR mesh of level {level} can be pooled at most {level} times, not {n_levels}")
    n_fine = 2**level
    nb = patch_vertices.shape[0]
    if patch_vertices.ndim != 2 or patch_vertices.shape[1] != (n_fine + 1) * (n_fine + 2) // 2:
        raise ValueError(f"patch table of shape {patch_vertices.shape} does not fit level {level}")
    patch_major = []  # coarsest first
    for current in range(level - n_levels, level + 1):
        n = 2**current
        step = n_fine // n
        points = grid_points(n)
        table = patch_vertices[:, grid_index(points[:, 0] * step, points[:, 1] * step, n_fine)]
        patch_major.append(table[:, grid_faces(n)].reshape(-1, 3))
    ordered = [patch_major[0]]
    rank = np.arange(len(patch_major[0]))  # position of each patch-major face in the ordered list
    for index in range(1, len(patch_major)):
        n = 2 ** (level - n_levels + index)
        parent_local = child_parent_template(n)
        parent_global = (np.arange(nb)[:, None] * (n // 2) ** 2 + parent_local[None, :]).reshape(-1)
        order = np.argsort(rank[parent_global], kind="stable")
        ordered.append(patch_major[index][order])
        rank = np.empty_like(order)
        rank[order] = np.arange(len(order))
    return ordered[::-1]


def subdivnet_parameter_count(n_base_faces: int, level: int, latent_dim: int,
                              encoder_channels: Sequence[int] = (16, 6), decoder_channels: Sequence[int] = (32, 16)) -> int:
    """Learnable parameters of :class:`SubdivNetAutoencoder` (module docstring): 19,675,855 for
    100 base faces, ``rl = 4``, ``hr = 1024`` (Tables 8.1, 8.11)."""
    convs = 0
    for c_in, c_out in zip([9, *encoder_channels[:-1]], encoder_channels):
        convs += 4 * c_in * c_out + c_out
    for c_in, c_out in zip([encoder_channels[-1], *decoder_channels], [*decoder_channels, 9]):
        convs += 4 * c_in * c_out + c_out
    flat = encoder_channels[-1] * n_base_faces * 4 ** (level - len(encoder_channels))
    return convs + 2 * flat * latent_dim + latent_dim + flat


# ----------------------------------------------------------------------------- layers


class SubdivConv(nn.Module):
    """SubdivNet's ``MeshConv`` with kernel size 3, stride 1, dilation 1 on ``(B, C_in, F) → (B, C_out, F)``
    (module docstring): the four ring terms per input channel mixed by a ``(1, 4)`` convolution,
    ``4 C_in C_out + C_out`` parameters."""

    def __init__(self, in_channels: int, out_channels: int):
        super().__init__()
        self.in_channels, self.out_channels = int(in_channels), int(out_channels)
        self.conv2d = nn.Conv2d(self.in_channels, self.out_channels, (1, 4), bias=True)

    def forward(self, x: torch.Tensor, neighbors: torch.Tensor) -> torch.Tensor:
        batch, channels, n_faces = x.shape
        ring = x.index_select(2, neighbors.reshape(-1)).reshape(batch, channels, n_faces, 3)
        terms = torch.stack([
            x,
            ring.sum(dim=-1),
            (ring.roll(1, dims=-1) - ring).abs().sum(dim=-1),
            (x.unsqueeze(-1) - ring).abs().sum(dim=-1),
        ], dim=-1)  # (B, C_in, F, 4)
        weight = self.conv2d.weight.reshape(self.out_channels, channels * 4)
        out = torch.matmul(terms.permute(0, 2, 1, 3).reshape(batch, n_faces, channels * 4), weight.t())
        return (out + self.conv2d.bias).transpose(1, 2)

    def extra_repr(self) -> str:
        return f"{self.in_channels}, {self.out_channels}, kernel_size=3"


def subdiv_pool(x: torch.Tensor) -> torch.Tensor:
    """Mean of the four consecutive children of every parent face: ``(B, C, 4F) → (B, C, F)``."""
    return x.reshape(x.shape[0], x.shape[1], -1, 4).mean(dim=-1)


def subdiv_unpool(x: torch.Tensor) -> torch.Tensor:
    """The parent's feature copied to its four children: ``(B, C, F) → (B, C, 4F)``."""
    return x.repeat_interleave(4, dim=2)


class _SubdivNetNetwork(nn.Module):
    """The layers of one SubdivNet autoencoder for one SR hierarchy (module docstring)."""

    def __init__(self, levels: list[np.ndarray], n_vertices: int, encoder_channels: Sequence[int],
                 decoder_channels: Sequence[int], latent_dim: int):
        super().__init__()
        faces = levels[0]
        counts = np.bincount(faces.reshape(-1), minlength=n_vertices)
        if (counts == 0).any():
            raise ValueError(f"{int((counts == 0).sum())} SR vertices lie in no face")
        self.register_buffer("faces", torch.as_tensor(faces.copy()), persistent=False)
        self.register_buffer("vertex_counts", torch.as_tensor(counts, dtype=torch.float32), persistent=False)
        for k, level_faces in enumerate(levels[:-1]):  # convolutions run on all levels but the coarsest
            self.register_buffer(f"neighbors_{k}", torch.as_tensor(face_neighbors(level_faces)), persistent=False)
        self.n_vertices = int(n_vertices)
        self.n_coarse, self.coarse_channels = len(levels[-1]), int(encoder_channels[-1])
        widths = [9, *encoder_channels]
        self.encoder = nn.ModuleList(SubdivConv(widths[i], widths[i + 1]) for i in range(len(encoder_channels)))
        flat = self.coarse_channels * self.n_coarse
        self.to_latent = nn.Linear(flat, latent_dim)
        self.from_latent = nn.Linear(latent_dim, flat)
        widths = [self.coarse_channels, *decoder_channels]
        self.decoder = nn.ModuleList(SubdivConv(widths[i], widths[i + 1]) for i in range(len(decoder_channels)))
        self.output = SubdivConv(decoder_channels[-1], 9)

    def neighbors(self, k: int) -> torch.Tensor:
        return getattr(self, f"neighbors_{k}")

    def vertices_to_faces(self, vertices: torch.Tensor) -> torch.Tensor:
        """``(B, n, 3)`` → ``(B, 9, F)``: the coordinates of the three vertices of every face."""
        per_face = vertices[:, self.faces]  # (B, F, 3, 3)
        return per_face.reshape(vertices.shape[0], -1, 9).transpose(1, 2)

    def faces_to_vertices(self, features: torch.Tensor) -> torch.Tensor:
        """``(B, 9, F)`` → ``(B, n, 3)``: every vertex the mean of its copies in the faces around it."""
        batch = features.shape[0]
        copies = features.transpose(1, 2).reshape(batch, -1, 3)  # (B, 3F, 3)
        total = copies.new_zeros(batch, self.n_vertices, 3).index_add_(1, self.faces.reshape(-1), copies)
        return total / self.vertex_counts.to(total.dtype)[None, :, None]

    def encode(self, vertices: torch.Tensor) -> torch.Tensor:
        x = self.vertices_to_faces(vertices)
        for k, conv in enumerate(self.encoder):
            x = subdiv_pool(F.relu(conv(x, self.neighbors(k))))
        return self.to_latent(x.flatten(1))

    def decode(self, latent: torch.Tensor) -> torch.Tensor:
        x = F.relu(self.from_latent(latent)).reshape(latent.shape[0], self.coarse_channels, self.n_coarse)
        depth = len(self.decoder)
        for step, conv in enumerate(self.decoder):
            x = F.relu(conv(subdiv_unpool(x), self.neighbors(depth - 1 - step)))
        return self.faces_to_vertices(self.output(x, self.neighbors(0)))


@register_model("subdivnet")
class SubdivNetAutoencoder(StandardizedMeshAutoencoder):
    """The SubdivNet autoencoder (§8.5, Table 8.11; module docstring) for one SR connectivity; the
    network exists once the model knows its SR mesh (``add_connectivity`` with the patch table).

    Args:
        n_vertices: vertices of the SR mesh.
        latent_dim: ``hr`` (1024, Table 8.1).
        encoder_channels: output channels of the encoder's convolutions, each followed by a pooling
            (``[16, 6]``: two poolings, Table 8.11).
        decoder_channels: output channels of the decoder's convolutions, each after an unpooling
            (``[32, 16]``); a last convolution maps to the 9 per-face coordinates.
        loss: ``"mse"`` (eq. 2.3, default) or ``"l1"`` (the papers' loss; :meth:`MeshAutoencoder.loss`).
    """

    per_connectivity = True
    input_kind = "semiregular"

    def __init__(self, n_vertices: int, latent_dim: int, encoder_channels: Sequence[int] = (16, 6),
                 decoder_channels: Sequence[int] = (32, 16), loss: str = "mse"):
        super().__init__(latent_dim, n_vertices)
        self.set_loss_kind(loss)
        self.encoder_channels = [int(c) for c in encoder_channels]
        self.decoder_channels = [int(c) for c in decoder_channels]
        if not self.encoder_channels or len(self.encoder_channels) != len(self.decoder_channels):
            raise ValueError(f"SubdivNet pools once per encoder convolution and unpools once per decoder convolution: "
                             f"encoder_channels {self.encoder_channels} and decoder_channels {self.decoder_channels} "
                             "need the same (positive) length")
        if any(c < 1 for c in self.encoder_channels + self.decoder_channels):
            raise ValueError("channels must be positive")
        self.network: _SubdivNetNetwork | None = None
        self._context: tuple[np.ndarray, int] | None = None

    def build_context(self, info: ConnectivityInfo) -> None:
        others = sorted(set(self.connectivities) - {info.key})
        if others:
            del self.connectivities[info.key]  # add_connectivity registered it before calling us
            raise ValueError(f"{type(self).__name__} handles one connectivity and already has {others}; "
                             f"build another model for {info.key!r}")
        patches = np.asarray(info.patch_vertices, dtype=np.int64)
        if self._context is not None and self._context[1] == info.level and np.array_equal(self._context[0], patches):
            return  # the same SR mesh (loading our own state, resuming): keep the layers and the optimizer's hold
        levels = subdivision_levels(patches, info.level, len(self.encoder_channels))
        given = np.sort(np.asarray(info.faces, dtype=np.int64), axis=1)
        ours = np.sort(levels[0], axis=1)
        if given.shape != ours.shape or not np.array_equal(np.unique(given, axis=0), np.unique(ours, axis=0)):
            raise ValueError(f"the faces of {info.key!r} are not those of its patch table (level {info.level})")
        device = next(self.parameters()).device if self.network is not None else None
        self.network = _SubdivNetNetwork(levels, info.n_vertices, self.encoder_channels, self.decoder_channels,
                                         self.latent_dim)
        if device is not None:
            self.network.to(device)
        self._context = (patches.copy(), int(info.level))

    def _require_network(self) -> _SubdivNetNetwork:
        if self.network is None:
            raise RuntimeError(f"{type(self).__name__} has no mesh yet: call add_connectivity(ConnectivityInfo(...)) "
                               "with the SR mesh (faces, template, patch_vertices, level) first")
        return self.network

    # ----------------------------------------------------------------- the autoencoder

    def encode(self, inputs: torch.Tensor, key: str | None = None) -> torch.Tensor:
        return self._require_network().encode(inputs)

    def decode(self, latent: torch.Tensor, key: str | None = None) -> torch.Tensor:
        return self._require_network().decode(latent)

    def extra_repr(self) -> str:
        return (f"n_vertices={self.n_vertices}, latent_dim={self.latent_dim}, encoder_channels={self.encoder_channels}, "
                f"decoder_channels={self.decoder_channels}")
