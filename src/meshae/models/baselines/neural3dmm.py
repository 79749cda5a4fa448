"""Neural3DMM, the spiral convolutional mesh autoencoder of Bouritsas et al. [BBP+19] (§4.2, §8.1; Tables 8.1, 8.2).

**Spiral sequences** ([BBP+19]; the authors' ``spiral_utils.get_spirals``). The spiral of
vertex ``v`` lists ``v``, then its one-ring counter-clockwise, then the next rings, each continuing
in the same rotational sense: ``S(v) = (v, R_1(v), R_2(v), ..., R_r(v))``. The first ring starts at
the neighbour on the shortest (Euclidean edge-length) path from ``v`` to a *reference vertex*
(for the reference vertex itself: its nearest neighbour), which fixes the one degree of freedom
the ordering has and makes it consistent across the mesh. With dilation ``d`` the spiral keeps
``v`` and every ``d``-th following entry (``s[:1] + s[1::d]``). Every spiral is then cut or padded
to a fixed length ``L`` with a dummy vertex of zero features; ``L`` is given per level or, by
default, the authors' ``int(mean + 2 std)`` of the dilated spiral lengths of the level. The
reference vertex of a coarser level is its vertex closest to the template's reference vertex
(authors). Construction is vectorized over all vertices (loops run over ring steps and over the
valence, :func:`ordered_one_rings`, :func:`spiral_sequences`).

**Spiral convolution**: ``f'(v) = W [f(s_1) ‖ ... ‖ f(s_L)] + b`` over the spiral ``s`` of ``v``
(one ``nn.Linear`` of ``L · C_in`` inputs: ``L · C_in · C_out + C_out`` parameters).

**Architecture** (the authors' DFAUST setting, Table 8.1's hr = 1024): the sampling hierarchy
of CoMA (:mod:`.sampling`, factors ``[4, 4, 4, 4]``), encoder ``[16, 32, 64, 128]`` (one spiral
convolution + ELU per level, then down-sampling), FC to ``hr``, FC to ``(n_4, 128)``, decoder
``[64, 32, 32, 16]`` (up-sampling, then spiral convolution + ELU per level), a last spiral
convolution to 3 channels without activation; spirals of 2 rings with dilation 2 on the two
finest levels and 1 ring without dilation on the others (``step_sizes = [2, 2, 1, 1]``,
``dilation = [2, 2, 1, 1]``). PyTorch's default initialization, as the authors.

Where we differ, and why:

* The authors keep the dummy vertex through the whole network, so their FC layers read and
  write ``n_4 + 1`` vertices (``(sizes[-1] + 1) · 128``); ours pad only inside the spiral
  convolution, so the FC layers have ``2 · 128 · hr + 128`` fewer parameters (262,272 at
  ``hr = 1024``). Table 8.1's 7,558,147 for FAUST is the authors' layout with ``n_4 = 27`` (the
  FAUST size CoMA's count implies) and spiral lengths ``(12, 14, 9, 9)`` — the only lengths that
  give it; we cannot check them without FAUST. The GALLOP horse: spiral lengths
  ``(12, 13, 9, 9)``, ``n_4 = 33``, 8,867,971 parameters with ``hr = 1024``.
* On a boundary the authors walk the open fan in both directions from the reference-given start
  and insert a dummy vertex between the halves; we start an open fan at its clockwise end, so it
  is walked once, counter-clockwise, without a gap. Non-manifold fans (several cycles) list the
  neighbours the walk did not reach after it, by index.
* Normalization (§8.1), loss and optimizer as for CoMA (:mod:`.coma`): whole-mesh
  standardization; the shared loop's Adam on the authors' L1 loss with their lr 1e-3 decayed by
  0.99 per epoch, weight decay 5e-5 and 300 epochs, but batch 4 instead of their 16 (the thesis
  gives no baseline settings): on the GALLOP horse (mean shape 108.7, 34 training frames, 300
  epochs) test RecErr 3.45 ± 0.15 over 3 seeds against 7.92 ± 0.61 at batch 16 and a constant rate
  (thesis 4.7 ± 0.1); seed 0: 5.33 at batch 16 with the decay, 6.99 at batch 4 without it
  (``conf/model/neural3dmm_*.yaml``).
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np
import scipy.sparse as sp
import torch
from scipy.sparse.csgraph import connected_components, dijkstra
from torch import nn
from torch.nn import functional as F

from meshae.models.base import register_model
from meshae.models.baselines.sampling import MeshHierarchy, Resampling, SampledMeshAutoencoder, mesh_edges

__all__ = ["Neural3DMM", "SpiralConv", "ordered_one_rings", "reference_starts", "spiral_sequences", "spiral_table"]


# --------------------------------------------------------------------------- spirals


def _member(sorted_codes: np.ndarray, codes: np.ndarray) -> np.ndarray:
    """``codes`` found in the sorted array ``sorted_codes`` (elementwise, any shape)."""
    if len(sorted_codes) == 0:
        return np.zeros(codes.shape, dtype=bool)
    position = np.minimum(np.searchsorted(sorted_codes, codes), len(sorted_codes) - 1)
    return sorted_codes[position] == codes


def _group_rank(groups: np.ndarray) -> np.ndarray:
    """Rank of every entry within its run of equal values of the sorted array ``groups``."""
    if len(groups) == 0:
        return groups.copy()
    starts = np.r_[0, np.flatnonzero(np.diff(groups)) + 1]
    lengths = np.diff(np.r_[starts, len(groups)])
    return np.arange(len(groups)) - np.repeat(starts, lengths)


def ordered_one_rings(faces: np.ndarray, n_vertices: int, start: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Every vertex's neighbours in counter-clockwise order (as the faces are oriented).

    Args:
        faces: ``(m, 3)`` consistently oriented faces.
        n_vertices: ``n``.
        start: ``(n,)`` neighbour to start each closed fan at (``-1`` or None: the smallest
            neighbour). An open fan (boundary vertex) starts at its clockwise end.

    Returns:
        ``fans (n, W)`` (``W`` the largest valence; ``-1`` pads) and ``valence (n,)``.
    """
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    faces = faces[(faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])]
    n = int(n_vertices)
    centre = faces.ravel()
    after = np.roll(faces, -1, axis=1).ravel()   # around `centre`, `following` comes after `after`
    following = np.roll(faces, -2, axis=1).ravel()
    step_keys, first = np.unique(centre * n + after, return_index=True)  # non-manifold: first corner wins
    step_to = following[first]
    has_predecessor = np.unique(centre * n + following)

    edges = mesh_edges(faces)
    rows = np.concatenate([edges[:, 0], edges[:, 1]])
    cols = np.concatenate([edges[:, 1], edges[:, 0]])
    order = np.lexsort((cols, rows))
    rows, cols = rows[order], cols[order]
    valence = np.bincount(rows, minlength=n)
    width = max(int(valence.max(initial=0)), 1)

    # start: the clockwise end of an open fan, else the given neighbour, else the smallest one
    if len(faces) == 0:
        raise ValueError("ordered_one_rings needs at least one face")
    starts = -np.ones(n, dtype=np.int64)
    with_neighbours, first_of = np.unique(rows, return_index=True)
    starts[with_neighbours] = cols[first_of]  # smallest neighbour (rows, cols sorted)
    if start is not None:
        start = np.asarray(start, dtype=np.int64)
        valid = (start >= 0) & _member(rows * n + cols, np.arange(n) * n + np.maximum(start, 0))
        starts[valid] = start[valid]
    open_end = _member(step_keys, rows * n + cols) & ~_member(has_predecessor, rows * n + cols)
    open_rows, first_open = np.unique(rows[open_end], return_index=True)
    starts[open_rows] = cols[open_end][first_open]  # the smallest such neighbour

    fans = -np.ones((n, width), dtype=np.int64)
    fans[:, 0] = starts
    active = starts >= 0
    vertex = np.arange(n)
    for k in range(1, width):
        keys = vertex * n + np.maximum(fans[:, k - 1], 0)
        position = np.minimum(np.searchsorted(step_keys, keys), len(step_keys) - 1)
        found = active & (step_keys[position] == keys)
        nxt = np.where(found, step_to[position], -1)
        seen = (fans[:, :k] == nxt[:, None]).any(axis=1)
        active = found & ~seen
        fans[active, k] = nxt[active]
        if not active.any():
            break
    # neighbours the walk did not reach (non-manifold vertex, several fans): after it, by index
    walked = fans >= 0
    walked_codes = np.sort((vertex[:, None] * n + fans)[walked])
    missing = ~_member(walked_codes, rows * n + cols)
    if missing.any():
        m_rows, m_cols = rows[missing], cols[missing]
        fans[m_rows, walked.sum(axis=1)[m_rows] + _group_rank(m_rows)] = m_cols
    return fans, valence


def reference_starts(vertices: np.ndarray, faces: np.ndarray, reference_position: np.ndarray) -> np.ndarray:
    """The neighbour every vertex's spiral starts at: the next vertex on its shortest path (edge
    lengths) to the reference vertex — the vertex closest to ``reference_position``, one per
    connected component — and, for a reference vertex, its nearest neighbour. ``-1``: isolated."""
    vertices = np.asarray(vertices, dtype=np.float64)
    n = len(vertices)
    edges = mesh_edges(faces)
    lengths = np.linalg.norm(vertices[edges[:, 0]] - vertices[edges[:, 1]], axis=1)
    lengths = lengths + 1e-9 * max(float(lengths.max(initial=0.0)), 1e-30)  # csgraph drops explicit zeros
    graph = sp.coo_matrix((lengths, (edges[:, 0], edges[:, 1])), shape=(n, n)).tocsr()
    _, component = connected_components(graph, directed=False)
    distance = np.linalg.norm(vertices - np.asarray(reference_position, dtype=np.float64), axis=1)
    order = np.lexsort((distance, component))
    sources = order[np.r_[True, component[order][1:] != component[order][:-1]]]
    _, predecessor, _ = dijkstra(graph, directed=False, indices=sources, return_predecessors=True, min_only=True)
    start = np.where(predecessor >= 0, predecessor, -1).astype(np.int64)
    # a source starts at its nearest neighbour
    rows = np.concatenate([edges[:, 0], edges[:, 1]])
    cols = np.concatenate([edges[:, 1], edges[:, 0]])
    at_source = np.isin(rows, sources)
    s_rows, s_cols = rows[at_source], cols[at_source]
    s_len = np.linalg.norm(vertices[s_rows] - vertices[s_cols], axis=1)
    order = np.lexsort((s_len, s_rows))
    s_rows, s_cols = s_rows[order], s_cols[order]
    head = np.r_[True, s_rows[1:] != s_rows[:-1]] if len(s_rows) else np.zeros(0, dtype=bool)
    start[s_rows[head]] = s_cols[head]
    return start


def spiral_sequences(fans: np.ndarray, valence: np.ndarray, rings: int,
                     dilation: int = 1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The dilated spirals of all vertices up to ``rings`` rings, as flat arrays sorted by
    ``(centre, rank)``: ``(centre, rank, vertex)``, rank 0 being the centre itself.

    Ring ``k + 1`` is collected by walking ring ``k`` in order; around each of its vertices ``u``
    the neighbours are taken counter-clockwise from where ``u``'s already visited neighbours end,
    and a vertex reached from several ``u`` keeps its first place.
    """
    if rings < 1 or dilation < 1:
        raise ValueError(f"spirals need rings >= 1 and dilation >= 1, got {rings} and {dilation}")
    n, width = fans.shape
    vertex = np.arange(n)
    valid = fans >= 0
    # ring 1: the ordered one-ring
    ring_c = np.repeat(vertex, valid.sum(1))
    ring_v = fans[valid]
    ring_p = _group_rank(ring_c)
    parts_c, parts_v, parts_k = [vertex, ring_c], [vertex, ring_v], [np.zeros(n, dtype=np.int64), ring_p + 1]
    visited = np.sort(np.concatenate([vertex * n + vertex, ring_c * n + ring_v]))
    offset = 1 + np.bincount(ring_c, minlength=n)
    for _ in range(1, rings):
        if len(ring_c) == 0:
            break
        candidates = fans[ring_v]  # (P, W) neighbours of every last-ring vertex u, counter-clockwise
        present = candidates >= 0
        seen = present & _member(visited, ring_c[:, None] * n + np.maximum(candidates, 0))
        val_u = np.maximum(valence[ring_v], 1)[:, None]
        columns = np.arange(width)[None, :]
        previous_seen = np.take_along_axis(seen, (columns - 1) % val_u, axis=1)
        transition = present & ~seen & previous_seen
        turn = np.where(transition.any(axis=1), transition.argmax(axis=1), 0)[:, None]
        place = (columns - turn) % val_u
        new = present & ~seen
        cand_c = np.broadcast_to(ring_c[:, None], new.shape)[new]
        cand_v = candidates[new]
        key = (cand_c * (n + 1) + np.broadcast_to(ring_p[:, None], new.shape)[new]) * width + place[new]
        order = np.argsort(key, kind="stable")
        codes = cand_c[order] * n + cand_v[order]
        _, first = np.unique(codes, return_index=True)
        chosen = order[np.sort(first)]
        ring_c, ring_v = cand_c[chosen], cand_v[chosen]
        ring_p = _group_rank(ring_c)
        parts_c.append(ring_c)
        parts_v.append(ring_v)
        parts_k.append(offset[ring_c] + ring_p)
        offset = offset + np.bincount(ring_c, minlength=n)
        visited = np.sort(np.concatenate([visited, ring_c * n + ring_v]))
    centre, vertices, rank = np.concatenate(parts_c), np.concatenate(parts_v), np.concatenate(parts_k)
    keep = (rank == 0) | ((rank - 1) % dilation == 0)
    centre, vertices, rank = centre[keep], vertices[keep], rank[keep]
    rank = np.where(rank == 0, 0, 1 + (rank - 1) // dilation)
    order = np.lexsort((rank, centre))
    return centre[order], rank[order], vertices[order]


def spiral_table(vertices: np.ndarray, faces: np.ndarray, reference_position: np.ndarray, rings: int,
                 dilation: int = 1, length: int | None = None) -> np.ndarray:
    """Spirals of all vertices as an ``(n, L)`` index table; ``n`` (one past the last vertex) is the
    zero-feature dummy that pads short spirals. ``length`` None: ``int(mean + 2 std)`` of the
    dilated spiral lengths (the authors' choice)."""
    n = len(vertices)
    start = reference_starts(vertices, faces, reference_position)
    fans, valence = ordered_one_rings(faces, n, start)
    centre, rank, members = spiral_sequences(fans, valence, rings, dilation)
    if length is None:
        lengths = np.bincount(centre, minlength=n)
        length = int(lengths.mean() + 2.0 * lengths.std())
    if length < 1:
        raise ValueError(f"spiral length must be at least 1, got {length}")
    table = np.full((n, int(length)), n, dtype=np.int64)
    inside = rank < length
    table[centre[inside], rank[inside]] = members[inside]
    return table


# --------------------------------------------------------------------------- layers


class SpiralConv(nn.Module):
    """``(B, n, C_in) → (B, n, C_out)``: a linear map of the concatenated features along every
    vertex's spiral (``spirals (n, L)``; index ``n`` reads zeros).

    The product ``Σ_l W_l x[s(v, l)]`` is computed in whichever order gathers fewer numbers: for
    ``C_out < C_in`` (the decoder) every spiral position's projection ``x W_lᵀ`` first, then the
    gather of ``C_out`` channels, else the gather of ``C_in`` channels, then the linear map. The
    weights are the same ``nn.Linear(L·C_in, C_out)`` either way. On the GALLOP elephant (42,321
    vertices, batch 4, one CPU thread) a training step takes ~10% less CPU time than gathering
    first in every layer (2.17 → 1.95 s, mean of 3 alternating measurements, 2026-12-25); with
    random spirals the finest decoder layer is 1.4x and the output layer 1.7x faster, the 3 → 16
    input layer 5x slower if projected first.
    """

    def __init__(self, in_channels: int, out_channels: int, spirals: np.ndarray):
        super().__init__()
        spirals = torch.as_tensor(np.asarray(spirals, dtype=np.int64))
        self.n_vertices, self.length = spirals.shape
        self.in_channels, self.out_channels = int(in_channels), int(out_channels)
        self.project_first = self.out_channels < self.in_channels
        self.register_buffer("spirals", spirals.reshape(-1).contiguous(), persistent=False)
        # the row of spiral position l of vertex s in the projections (n + 1, L, C_out), flattened
        self.register_buffer("projected_rows", (spirals * self.length + torch.arange(self.length)).reshape(-1),
                             persistent=False)
        self.linear = nn.Linear(self.length * self.in_channels, self.out_channels)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        padded = F.pad(x, (0, 0, 0, 1))  # the dummy vertex n
        batch = x.shape[0]
        if not self.project_first:
            gathered = padded.index_select(1, self.spirals).reshape(batch, self.n_vertices, -1)
            return self.linear(gathered)
        weight = self.linear.weight.view(self.out_channels, self.length, self.in_channels)
        projected = padded @ weight.permute(2, 1, 0).reshape(self.in_channels, -1)  # (B, n + 1, L·C_out)
        rows = projected.reshape(batch, -1, self.out_channels).index_select(1, self.projected_rows)
        return rows.reshape(batch, self.n_vertices, self.length, self.out_channels).sum(2) + self.linear.bias

    def extra_repr(self) -> str:
        order = "project, then gather" if self.project_first else "gather, then project"
        return (f"{self.in_channels}, {self.out_channels}, vertices={self.n_vertices}, "
                f"spiral_length={self.length}, {order}")


class _Neural3DMMNetwork(nn.Module):
    def __init__(self, hierarchy: MeshHierarchy, spirals: Sequence[np.ndarray], encoder_channels: Sequence[int],
                 decoder_channels: Sequence[int], latent_dim: int):
        super().__init__()
        levels = hierarchy.n_levels
        self.n_coarse, self.coarse_channels = hierarchy.sizes[-1], decoder_channels[0]
        self.down = nn.ModuleList(Resampling(hierarchy.kept[i][:, None], None, dim=1) for i in range(levels))
        self.up = nn.ModuleList(Resampling(hierarchy.up_index[i], hierarchy.up_weight[i], dim=1) for i in range(levels))
        widths = [3, *encoder_channels]
        self.encoder = nn.ModuleList(SpiralConv(widths[i], widths[i + 1], spirals[i]) for i in range(levels))
        self.to_latent = nn.Linear(self.n_coarse * encoder_channels[-1], latent_dim)
        self.from_latent = nn.Linear(latent_dim, self.n_coarse * decoder_channels[0])
        self.decoder = nn.ModuleList(
            SpiralConv(decoder_channels[step], decoder_channels[step + 1], spirals[levels - 1 - step])
            for step in range(levels))
        self.output = SpiralConv(decoder_channels[-1], 3, spirals[0])

    def encode(self, inputs: torch.Tensor) -> torch.Tensor:
        x = inputs
        for level, conv in enumerate(self.encoder):
            x = self.down[level](F.elu(conv(x)))
        return self.to_latent(x.reshape(x.shape[0], -1))

    def decode(self, latent: torch.Tensor) -> torch.Tensor:
        x = self.from_latent(latent).reshape(latent.shape[0], self.n_coarse, self.coarse_channels)
        levels = len(self.decoder)
        for step, conv in enumerate(self.decoder):
            x = F.elu(conv(self.up[levels - 1 - step](x)))
        return self.output(x)


def _per_level(value: int | Sequence[int] | None, levels: int, name: str) -> list[int | None]:
    if value is None:
        return [None] * levels
    if isinstance(value, (int, np.integer)):
        return [int(value)] * levels
    value = [int(v) for v in value]
    if len(value) != levels:
        raise ValueError(f"{name} needs one entry per level ({levels}), got {value}")
    return value


@register_model("neural3dmm")
class Neural3DMM(SampledMeshAutoencoder):
    """Neural3DMM [BBP+19] for one connectivity (module docstring); the network exists once the
    model knows its mesh (``add_connectivity``).

    Args:
        n_vertices: ``n`` of the connectivity.
        latent_dim: ``hr`` (Table 8.1: 1024).
        encoder_channels: one spiral convolution per level (``[16, 32, 64, 128]``).
        decoder_channels: the FC layer's channels at the coarsest level, then one per level from
            coarse to fine (``[128, 64, 32, 32, 16]``); a last convolution maps to 3.
        downsampling_factors: decimation factor per level (``[4, 4, 4, 4]``).
        spiral_rings: rings per level (``[2, 2, 1, 1]``, the authors' ``step_sizes``).
        dilation: per level (``[2, 2, 1, 1]``).
        spiral_lengths: fixed spiral length per level (int: all levels); None: the authors'
            ``int(mean + 2 std)`` of each level's dilated spiral lengths.
        reference_vertex: template vertex the spirals are oriented by.
        loss: ``"mse"`` (eq. 2.3, default) or ``"l1"`` (the papers' loss; :meth:`MeshAutoencoder.loss`).
    """

    def __init__(self, n_vertices: int, latent_dim: int, encoder_channels: Sequence[int] = (16, 32, 64, 128),
                 decoder_channels: Sequence[int] = (128, 64, 32, 32, 16),
                 downsampling_factors: Sequence[float] = (4, 4, 4, 4), spiral_rings: int | Sequence[int] = (2, 2, 1, 1),
                 dilation: int | Sequence[int] = (2, 2, 1, 1), spiral_lengths: int | Sequence[int] | None = None,
                 reference_vertex: int = 0, loss: str = "mse"):
        super().__init__(n_vertices, latent_dim, downsampling_factors)
        self.set_loss_kind(loss)
        levels = len(self.downsampling_factors)
        self.encoder_channels = [int(c) for c in encoder_channels]
        self.decoder_channels = [int(c) for c in decoder_channels]
        if len(self.encoder_channels) != levels or len(self.decoder_channels) != levels + 1:
            raise ValueError(f"Neural3DMM with {levels} levels needs {levels} encoder_channels and {levels + 1} "
                             f"decoder_channels, got {self.encoder_channels} and {self.decoder_channels}")
        if min(self.encoder_channels + self.decoder_channels) < 1:
            raise ValueError("channels must be positive")
        self.spiral_rings = _per_level(spiral_rings, levels, "spiral_rings")
        self.dilation = _per_level(dilation, levels, "dilation")
        self.spiral_lengths = _per_level(spiral_lengths, levels, "spiral_lengths")
        if min(self.spiral_rings) < 1 or min(self.dilation) < 1:
            raise ValueError(f"spiral_rings and dilation must be at least 1, got {self.spiral_rings}, {self.dilation}")
        if any(length is not None and length < 1 for length in self.spiral_lengths):
            raise ValueError(f"spiral_lengths must be at least 1, got {self.spiral_lengths}")
        if not 0 <= int(reference_vertex) < self.n_vertices:
            raise ValueError(f"reference_vertex must index the {self.n_vertices} vertices, got {reference_vertex}")
        self.reference_vertex = int(reference_vertex)
        self.spirals: list[np.ndarray] = []
        self.network: _Neural3DMMNetwork | None = None

    def build_network(self, hierarchy: MeshHierarchy, restored: Mapping[str, Any]) -> None:
        levels = hierarchy.n_levels
        if restored:
            spirals = [np.asarray(restored[f"spirals_{i}"], dtype=np.int64) for i in range(levels)]
        else:
            reference = hierarchy.vertices[0][self.reference_vertex]
            spirals = [spiral_table(hierarchy.vertices[i], hierarchy.faces[i], reference, self.spiral_rings[i],
                                    self.dilation[i], self.spiral_lengths[i]) for i in range(levels)]
        self.spirals = spirals
        self.network = _Neural3DMMNetwork(hierarchy, spirals, self.encoder_channels, self.decoder_channels, self.latent_dim)

    def context_arrays(self) -> dict[str, np.ndarray]:
        return {f"spirals_{i}": table for i, table in enumerate(self.spirals)}

    @property
    def spiral_sizes(self) -> list[int]:
        """The spiral length ``L`` of every convolved level."""
        return [table.shape[1] for table in self.spirals]
