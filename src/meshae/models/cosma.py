"""CoSMA: convolutional semi-regular mesh autoencoders, spatial and spectral (§5.2, Table 5.1).

One model for all SR meshes of a collection, whatever their connectivity: every patch (one per
base face, 153 vertices at ``rl = 4``) is padded with ``PS = 2`` rings of its neighbourhood
(Algorithm 2, :mod:`meshae.patches.padding`), translated to zero mean (§8.1; the patch centres
are kept to reassemble, §8.4), and autoencoded on its own by shared weights to ``hr_p`` values;
a shape's embedding is the concatenation of its patch codes, ``hr = hr_p · #patches`` (§5.2.4).
The decoder returns the unpadded patch; :meth:`denormalize` adds the centres back and averages
the copies of vertices shared by neighbouring patches.

Architecture (Table 5.1, ``rl = 4``, ``hr_p = 10``; features ``(•, C, nodes)``)::

    spatial CoSMA (ReLU)                     spectral CoSMA (ELU)
    input           (•, 3, 267)              input           (•, 3, 267)
    HexConv KS=2    (•, 16, 267)     912     ChebConv K=6    (•, 16, 267)     304
    pooling         (•, 16, 78)              pooling         (•, 16, 78)
    HexConv KS=1    (•, 32, 78)    3,584     ChebConv K=6    (•, 32, 78)    3,104
    pooling         (•, 32, 15)              pooling         (•, 32, 15)
    FC              (•, 10)        8,010     FC              (•, 10)        4,810
    FC              (•, 32, 15)    8,800     FC              (•, 32, 15)    5,280
    unpooling       (•, 32, 78)              unpooling       (•, 32, 78)
    HexConv KS=1    (•, 16, 78)    3,584     ChebConv K=6    (•, 32, 78)    6,176
    unpooling       (•, 16, 267)             unpooling       (•, 32, 267)
    HexConv KS=2    (•, 16, 267)   4,864     ChebConv K=6    (•, 16, 267)   3,088
    HexConv KS=1    (•, 3, 267)      336     ChebConv K=6    (•, 3, 267)      291
    total                         30,090                                   23,053

Node sets: the padded patch has 267 vertices; the layers run on the full triangle of 276 nodes
around it (9 corner nodes copy their nearest padded vertices), because pooling keeps the even
lattice points and those of the 276-triangle are the 78-node triangle of level 3 with a 1-ring,
whose even points inside the patch are the 15 nodes of level 2 (:mod:`meshae.patches.grid`).
The spectral authors' code does the same (its 276-node graph), and the thesis's text speaks of
276 where Table 5.1 lists the 267 distinct values. Both models use the same node sets.

Details the thesis leaves open, settled by the authors' code
(``Fraunhofer-SCAI/conv_sr_mesh_autoencoder`` spatial, written for ``rl = 3``;
``Fraunhofer-SCAI/spectral_cosma``, ``rl = 3`` and ``4``):

* Layer order as Table 5.1: convolution → activation → pooling in the encoder; FC to the code
  (no activation on the code); FC → unpooling → convolution → activation twice in the decoder;
  a last convolution without activation.
* Spatial: hexagonal convolutions without bias (Table 5.1's 912 = 3·16·19; the text's "biased
  ReLU" has no parameters in the counts, and the authors pass ``bias=False``); hexagdly's
  kernels are the parameters (:mod:`meshae.nn.hexconv`; by default evaluated as one ``conv2d``
  on the axial array, the same function). The 15-node level is held in hexagdly's 5×5 array
  and the FC layers read / write all 25 cells (800 = 32·25; the 10 cells outside the patch are
  zero on the way in and discarded on the way out), as the authors' 3×3 array at ``rl = 3``.
  ReLU after the decoder's FC too (authors). hexagdly's initialization.
* Spectral: the convolution of torch_geometric's ChebConv (symmetric normalization,
  ``λ_max = 2``, bias; :class:`meshae.nn.ChebConv` computes it batched, same outputs); no
  activation after either FC layer (authors). Xavier-uniform initialization, gain 0.2 inside the
  blocks, 1 for the last convolution and the FC layers, zero biases (the authors'
  ``reset_parameters``).
* The decoder's last convolution runs on the padded level; its output is read at the 153 patch
  nodes (the authors mask the padding out of the loss).
* The thesis's Adam learning rates (§8.1): **1e-3 for the spatial, 1e-4 for the spectral
  CoSMA** — a ``train.lr`` setting (``conf/model/cosma_*.yaml`` note it). The authors' scripts
  train on batches of 100 patches.

Where the thesis and the authors' code differ, or we do:

* Surface-aware loss: the thesis trains CoSMA with it (§5.2.3, §8.5.2); the spectral authors'
  script defaults to the masked patch MSE (``--surface_aware_loss False``) and the spatial
  script has only the latter. Default here: surface-aware.
* Rotation augmentation (§8.1: 0°, 120°, 240°): the authors store all three rotations of every
  patch in the dataset (three times the data); here each patch of each training frame is
  rotated by a random multiple of 120° drawn from torch's global RNG (:meth:`CoSMA.augment`),
  which the training checkpoint restores. The rotation is a permutation of the patch grid
  (:meth:`meshae.patches.grid.PatchGrid.rotation`); the network reconstructs the rotated patch
  and the loss compares it with the rotated target. ``rotation_augment=False`` turns it off
  (the thesis augments GALLOP and FAUST).
* Padding near irregular corners and at the shape boundary: see :mod:`meshae.patches.padding`.
* Spatial node sets: the authors' arrays hold the 2-ring of the patch (21×21 at ``rl = 4``) and
  pool to the 1-ring of level 3 (75 vertices, 11×11); we use the spectral model's full
  triangles (276 → 78 → 15 in 23×23 / 12×12 / 5×5 arrays), which Table 5.1 lists for both.
* Hexagonal convolutions are masked to the node set (see :mod:`meshae.nn.hexconv`); the
  authors' arrays let the empty cells carry responses and centre each patch by the mean over
  the whole array, padding and empty cells included, where we centre by the patch's own mean.
* Pooling at the rim of the node set drops opposite neighbour pairs (exact for linear fields,
  :func:`meshae.patches.grid.pooling_map`) where the authors average the neighbours present.

Loss (§5.2.3): the surface-aware MSE of eq. (5.9) — the squared error of every patch vertex
weighted by ``1 / |P_i|``, the number of patches vertex ``i`` belongs to, averaged over the
``m`` vertices of the patch and over patches; its mean over a mesh's patches is ``n / (j m)``
times the mesh's vertex MSE (eqs. 5.10–5.12). ``surface_aware=False`` gives the plain patch
MSE (Table 8.11's ablation).
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np
import torch
from torch import nn

from meshae.models.base import ConnectivityInfo, register_model
from meshae.models.patch_pca import PatchModel, PatchTables
from meshae.nn.chebconv import DEFAULT_CHEB_BACKEND, ChebConv
from meshae.nn.hexconv import DEFAULT_HEX_BACKEND, HexConv
from meshae.nn.patch_ops import PatchPool, PatchUnpool
from meshae.patches.grid import patch_hierarchy
from meshae.patches.padding import pad_patches, padding_tensors, patch_padding

__all__ = ["CoSMA", "SpatialCoSMA", "SpectralCoSMA", "AugmentedBatch"]


class AugmentedBatch(NamedTuple):
    """What :meth:`CoSMA.augment` returns: the frames and a rotation per patch (``None``: none).

    The rotation of a patch is a re-gridding of its vertices, not a change of their positions,
    so it cannot be folded into the frames; :meth:`CoSMA.training_loss` consumes both.
    """

    vertices: torch.Tensor
    rotations: torch.Tensor | None


class _Context:
    """Per-connectivity tensors: padding tables and surface-aware weights, cached per device."""

    def __init__(self, info: ConnectivityInfo, level: int, padding: int, patch_tables: PatchTables):
        tables = patch_padding(info.patch_vertices, level, padding)
        self.index, self.weight = padding_tensors(tables)
        self.patch_tables = patch_tables  # the patch table and multiplicity PatchModel keeps
        multiplicity = patch_tables.multiplicity
        self.surface_weight = (1.0 / multiplicity[patch_tables.patches]).to(torch.float32)  # (nb, P), eq. (5.9)
        self.boundary = tables.boundary
        self._device = torch.device("cpu")

    @property
    def patches(self) -> torch.Tensor:
        return self.patch_tables.patches

    def to(self, device: torch.device) -> "_Context":
        if device != self._device:
            self.index, self.weight = self.index.to(device), self.weight.to(device)
            self.surface_weight = self.surface_weight.to(device)
            self.patch_tables.to(device)
            self._device = device
        return self


class _XavierLinear(nn.Linear):
    """``nn.Linear`` initialized Xavier-uniform with zero bias (the spectral authors' init)."""

    def reset_parameters(self) -> None:
        nn.init.xavier_uniform_(self.weight)
        if self.bias is not None:
            nn.init.zeros_(self.bias)


class _Scatter(nn.Module):
    """Nodes ``(B, C, n)`` → flat array cells ``(B, C, H·W)`` (zeros elsewhere), and back."""

    def __init__(self, cells: torch.Tensor, n_cells: int):
        super().__init__()
        self.n_cells = int(n_cells)
        self.register_buffer("cells", cells, persistent=False)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        out = x.new_zeros(*x.shape[:-1], self.n_cells)
        out[..., self.cells] = x
        return out

    def gather(self, x: torch.Tensor) -> torch.Tensor:
        return x[..., self.cells]


class CoSMA(PatchModel):
    """Base of the two CoSMA models: padding, centring, rotation, loss, embedding (see the module docstring).

    Args:
        latent_dim: ``hr_p``, code size per patch (10 in the thesis).
        level: SR refinement level of the patches (4; Table 5.1 is for ``rl = 4``).
        padding: padding size ``PS`` (2).
        channels: the two hidden channel counts (16, 32).
        surface_aware: train with the surface-aware MSE of eq. (5.9); False: plain patch MSE.
        rotation_augment: rotate each training patch by a random multiple of 120° (§8.1); an
            epoch then passes three times over the training frames, as the authors' epoch runs
            over the three rotated copies of every patch (:meth:`passes_per_epoch`).
        patches_per_batch: batches of about this many patches (the authors': 100), see
            :meth:`PatchModel.frames_per_batch`; None: ``train.batch_size`` frames.
        patch_scale: factor on the centred patch coordinates before the network (and its inverse
            after): ``1.0`` feeds the patches as the thesis does (coordinates of a mesh in [-1, 1]);
            ``"auto"`` makes the centred training patches unit-RMS (:meth:`setup`). See
            :attr:`PATCH_SCALE_NOTE`.
    """

    PATCH_SCALE_NOTE = (
        "At rl = 4 a GALLOP patch spans a few hundredths of the [-1, 1] frame, so the spectral CoSMA's "
        "pre-activations stay near 0.01 and ELU (linear to first order there) leaves the trained network "
        "effectively linear: replacing ELU by the identity changes its training loss by < 1 %. Unit-RMS "
        "patches (patch_scale='auto') make it nonlinear (the identity then triples the loss) but give the "
        "same RecErr (30 epochs: 1.75 / 6.09 / 32.9 against 1.75 / 5.98 / 32.9): linearity is not what "
        "limits it (README, 'Our CoSMAs on GALLOP'). ReLU is scale-free: the spatial CoSMA is unaffected."
    )

    def __init__(self, latent_dim: int = 10, level: int = 4, padding: int = 2, channels: Sequence[int] = (16, 32),
                 surface_aware: bool = True, rotation_augment: bool = True, patches_per_batch: int | None = None,
                 patch_scale: float | str = 1.0):
        super().__init__(latent_dim, level, patches_per_batch)
        if patch_scale != "auto" and not (isinstance(patch_scale, (int, float)) and patch_scale > 0):
            raise ValueError(f"{type(self).__name__}: patch_scale must be a positive number or 'auto', got {patch_scale!r}")
        self.patch_scale = patch_scale
        # the factor in use; persistent, so a saved model keeps the one fitted by setup()
        self.register_buffer("input_scale", torch.tensor(1.0 if patch_scale == "auto" else float(patch_scale)))
        if level < 2:
            raise ValueError(f"{type(self).__name__} pools twice: refinement level must be at least 2, got {level}")
        channels = [int(c) for c in channels]
        if len(channels) != 2:
            raise ValueError(f"{type(self).__name__} has two convolution blocks: channels needs two entries, got {channels}")
        self.padding = int(padding)
        self.channels = channels
        self.surface_aware = bool(surface_aware)
        self.rotation_augment = bool(rotation_augment)
        self.hierarchy = patch_hierarchy(self.level, self.padding, 2)
        top = self.hierarchy.grids[0]
        self.n_nodes = top.n_nodes
        self.register_buffer("patch_nodes", torch.as_tensor(top.patch_nodes, dtype=torch.long), persistent=False)
        self.register_buffer("node_rotations", torch.as_tensor(np.stack([top.rotation(t) for t in range(3)]), dtype=torch.long),
                             persistent=False)
        self.register_buffer("patch_rotations", torch.as_tensor(np.stack([top.patch_rotation(t) for t in range(3)]),
                                                                dtype=torch.long), persistent=False)
        self._contexts: dict[str, _Context] = {}

    def passes_per_epoch(self) -> int:
        return 3 if self.rotation_augment else 1

    def _load_from_state_dict(self, state_dict, prefix, *args, **kwargs):
        # models saved before patch_scale existed were trained on unscaled patches
        # (as BatchNorm fills in a missing num_batches_tracked)
        state_dict.setdefault(prefix + "input_scale", torch.tensor(1.0))
        super()._load_from_state_dict(state_dict, prefix, *args, **kwargs)

    def setup(self, train) -> None:
        """With ``patch_scale="auto"``: ``input_scale = 1 / RMS`` of the centred (unpadded)
        patch coordinates of all training frames ``{key: (T, n, 3)}``."""
        if self.patch_scale != "auto":
            return
        total, count = 0.0, 0
        for key, frames in train.items():
            patches = frames[:, self._context(key, frames.device).patches]
            centred = patches - patches.mean(dim=2, keepdim=True)
            total += float((centred.double() ** 2).sum())
            count += centred.numel()
        if count == 0 or total <= 0.0:
            raise ValueError(f"{type(self).__name__}: patch_scale='auto' needs non-degenerate training patches")
        self.input_scale.fill_(1.0 / np.sqrt(total / count))

    # ----------------------------------------------------------------- context

    def build_context(self, info: ConnectivityInfo) -> None:
        super().build_context(info)  # level check, patch table for reassembly
        self._contexts[info.key] = _Context(info, self.level, self.padding, self._tables[info.key])

    def _context(self, key: str, device: torch.device) -> _Context:
        return self._contexts[self._key(key)].to(device)

    # ----------------------------------------------------------------- normalization

    def normalize(self, vertices: torch.Tensor, key: str | None = None, rotations: torch.Tensor | None = None):
        """Padded, centred patches ``(B, nb, n_nodes, 3)`` (rotated per patch if ``rotations (B, nb)``
        is given) and the patch centres ``(B, nb, 1, 3)`` (means of the unpadded patches, §8.4)."""
        context = self._context(key, vertices.device)
        centres = vertices[:, context.patches].mean(dim=2, keepdim=True)
        padded = (pad_patches(vertices, context.index, context.weight) - centres) * self.input_scale
        if rotations is not None:
            order = self.node_rotations[rotations]  # (B, nb, n_nodes)
            padded = torch.gather(padded, 2, order[..., None].expand(-1, -1, -1, padded.shape[-1]))
        return padded, centres

    def denormalize(self, output, state, key=None):
        """Undo the patch scale, add the centres back, average shared vertices."""
        return super().denormalize(output / self.input_scale, state, key)

    # ----------------------------------------------------------------- autoencoder

    def encode_patches(self, patches: torch.Tensor) -> torch.Tensor:
        """``(•, 3, n_nodes)`` padded patches → ``(•, hr_p)`` codes (subclasses)."""
        raise NotImplementedError

    def decode_patches(self, codes: torch.Tensor) -> torch.Tensor:
        """``(•, hr_p)`` codes → ``(•, 3, n_nodes)`` padded patches (subclasses)."""
        raise NotImplementedError

    def encode(self, inputs: torch.Tensor, key: str | None = None) -> torch.Tensor:
        """Padded centred patches ``(B, nb, n_nodes, 3)`` → concatenated codes ``(B, nb · hr_p)``."""
        batch, n_patches = inputs.shape[:2]
        codes = self.encode_patches(inputs.reshape(batch * n_patches, self.n_nodes, 3).transpose(1, 2))
        return codes.reshape(batch, n_patches * self.latent_dim)

    def decode(self, latent: torch.Tensor, key: str | None = None) -> torch.Tensor:
        """Concatenated codes ``(B, nb · hr_p)`` → centred unpadded patches ``(B, nb, P, 3)``."""
        batch = latent.shape[0]
        codes = latent.reshape(-1, self.latent_dim)
        padded = self.decode_patches(codes)  # (B nb, 3, n_nodes)
        patches = padded[:, :, self.patch_nodes].transpose(1, 2)
        return patches.reshape(batch, -1, self.patch_size, 3)

    # ----------------------------------------------------------------- training

    def augment(self, vertices: torch.Tensor, key: str | None = None) -> AugmentedBatch:
        """A random rotation (0°, 120°, 240°) of every patch of every frame, from torch's global RNG."""
        if not self.rotation_augment:
            return AugmentedBatch(vertices, None)
        n_patches = self._contexts[self._key(key)].patches.shape[0]
        rotations = torch.randint(0, 3, (vertices.shape[0], n_patches)).to(vertices.device)
        return AugmentedBatch(vertices, rotations)

    def patch_loss(self, reconstruction: torch.Tensor, target: torch.Tensor, weights: torch.Tensor | None) -> torch.Tensor:
        """Eq. (5.9) averaged over patches and frames: ``mean_{b,p} (1/m) Σ_i w_i |v̂ - v|²``
        (``weights None``: the plain patch MSE, eq. 5.8)."""
        squared = ((reconstruction - target) ** 2).sum(dim=-1)  # (B, nb, P)
        if weights is not None:
            squared = squared * weights
        return squared.mean()

    def training_loss(self, vertices: torch.Tensor, key: str | None = None) -> torch.Tensor:
        """Loss of one batch: rotate patches (augmentation), pad, centre, autoencode, compare the
        decoded patches with the (rotated) patches, surface-aware or plain."""
        self.check_input(vertices, key)
        batch = self.augment(vertices, key)
        inputs, _ = self.normalize(batch.vertices, key, rotations=batch.rotations)
        reconstruction = self.decode(self.encode(inputs, key), key)
        target = inputs[:, :, self.patch_nodes]  # the patch nodes of the padded input are the patch
        weights = None
        if self.surface_aware:
            weights = self._context(key, vertices.device).surface_weight  # (nb, P)
            if batch.rotations is not None:
                weights = torch.gather(weights.expand(vertices.shape[0], -1, -1), 2, self.patch_rotations[batch.rotations])
        # in the mesh's units whatever input_scale is (one loss scale for every run)
        return self.patch_loss(reconstruction, target, weights) / self.input_scale ** 2


@register_model("cosma_spatial")
class SpatialCoSMA(CoSMA):
    """Spatial CoSMA: hexagonal convolutions (hexagdly's kernels), ReLU; Table 5.1 (30,090 parameters at ``hr_p = 10``).

    Thesis training setting (§8.1): Adam, ``train.lr = 1e-3``.

    Args (beyond :class:`CoSMA`'s):
        kernel_sizes: ``KS`` of the five hexagonal convolutions (2, 1, 1, 2, 1).
        hex_backend: ``"axial"``, ``"hexagdly"`` or ``"gather"`` (:mod:`meshae.nn.hexconv`; same outputs).
    """

    def __init__(self, latent_dim: int = 10, level: int = 4, padding: int = 2, channels: Sequence[int] = (16, 32),
                 kernel_sizes: Sequence[int] = (2, 1, 1, 2, 1), surface_aware: bool = True, rotation_augment: bool = True,
                 hex_backend: str = DEFAULT_HEX_BACKEND, patches_per_batch: int | None = None,
                 patch_scale: float | str = 1.0):
        super().__init__(latent_dim, level, padding, channels, surface_aware, rotation_augment, patches_per_batch,
                         patch_scale)
        kernel_sizes = [int(k) for k in kernel_sizes]
        if len(kernel_sizes) != 5:
            raise ValueError(f"SpatialCoSMA has five hexagonal convolutions: kernel_sizes needs five entries, got {kernel_sizes}")
        self.kernel_sizes = kernel_sizes
        g0, g1, g2 = self.hierarchy.grids
        c1, c2 = self.channels
        rows, cols, (height, width) = g2.hex_array()
        self.code_array = (height, width)
        self.to_array = _Scatter(torch.as_tensor(rows * width + cols, dtype=torch.long), height * width)
        flat = c2 * height * width  # 800 = 32 x 5 x 5 at rl = 4
        self.encoder = nn.ModuleDict({
            "conv1": HexConv(3, c1, kernel_sizes[0], g0, backend=hex_backend),
            "pool1": PatchPool(self.hierarchy, 0),
            "conv2": HexConv(c1, c2, kernel_sizes[1], g1, backend=hex_backend),
            "pool2": PatchPool(self.hierarchy, 1),
            "fc": nn.Linear(flat, self.latent_dim),
        })
        self.decoder = nn.ModuleDict({
            "fc": nn.Linear(self.latent_dim, flat),
            "unpool1": PatchUnpool(self.hierarchy, 1),
            "conv1": HexConv(c2, c1, kernel_sizes[2], g1, backend=hex_backend),
            "unpool2": PatchUnpool(self.hierarchy, 0),
            "conv2": HexConv(c1, c1, kernel_sizes[3], g0, backend=hex_backend),
            "conv3": HexConv(c1, 3, kernel_sizes[4], g0, backend=hex_backend),
        })
        self.act = nn.ReLU()

    def encode_patches(self, patches: torch.Tensor) -> torch.Tensor:
        e = self.encoder
        x = e["pool1"](self.act(e["conv1"](patches)))
        x = e["pool2"](self.act(e["conv2"](x)))  # (•, 32, 15)
        return e["fc"](self.to_array(x).flatten(1))

    def decode_patches(self, codes: torch.Tensor) -> torch.Tensor:
        d = self.decoder
        x = self.act(d["fc"](codes)).reshape(codes.shape[0], self.channels[1], -1)
        x = self.to_array.gather(x)  # the 15 nodes of the 5x5 array
        x = self.act(d["conv1"](d["unpool1"](x)))
        x = self.act(d["conv2"](d["unpool2"](x)))
        return d["conv3"](x)


@register_model("cosma_spectral")
class SpectralCoSMA(CoSMA):
    """Spectral CoSMA: Chebyshev convolutions, ELU; Table 5.1 (23,053 parameters at ``hr_p = 10``).

    Thesis training setting (§8.1): Adam, ``train.lr = 1e-4``.

    Args (beyond :class:`CoSMA`'s):
        K: Chebyshev polynomials per convolution (6).
        cheb_backend: how ``L̂ x`` is computed (:mod:`meshae.nn.chebconv`; same outputs).
    """

    def __init__(self, latent_dim: int = 10, level: int = 4, padding: int = 2, channels: Sequence[int] = (16, 32),
                 K: int = 6, surface_aware: bool = True, rotation_augment: bool = True,
                 cheb_backend: str = DEFAULT_CHEB_BACKEND, patches_per_batch: int | None = None,
                 patch_scale: float | str = 1.0):
        super().__init__(latent_dim, level, padding, channels, surface_aware, rotation_augment, patches_per_batch,
                         patch_scale)
        self.K = int(K)
        g0, g1, g2 = self.hierarchy.grids
        c1, c2 = self.channels
        flat = c2 * g2.n_nodes  # 480 = 32 x 15 at rl = 4
        block = dict(K=self.K, backend=cheb_backend, gain=0.2)
        self.encoder = nn.ModuleDict({
            "conv1": ChebConv(3, c1, grid=g0, **block),
            "pool1": PatchPool(self.hierarchy, 0),
            "conv2": ChebConv(c1, c2, grid=g1, **block),
            "pool2": PatchPool(self.hierarchy, 1),
            "fc": _XavierLinear(flat, self.latent_dim),
        })
        self.decoder = nn.ModuleDict({
            "fc": _XavierLinear(self.latent_dim, flat),
            "unpool1": PatchUnpool(self.hierarchy, 1),
            "conv1": ChebConv(c2, c2, grid=g1, **block),
            "unpool2": PatchUnpool(self.hierarchy, 0),
            "conv2": ChebConv(c2, c1, grid=g0, **block),
            "conv3": ChebConv(c1, 3, self.K, g0, backend=cheb_backend, gain=1.0),
        })
        self.act = nn.ELU()

    def encode_patches(self, patches: torch.Tensor) -> torch.Tensor:
        e = self.encoder
        x = e["pool1"](self.act(e["conv1"](patches)))
        x = e["pool2"](self.act(e["conv2"](x)))  # (•, 32, 15)
        return e["fc"](x.flatten(1))

    def decode_patches(self, codes: torch.Tensor) -> torch.Tensor:
        d = self.decoder
        x = d["fc"](codes).reshape(codes.shape[0], self.channels[1], -1)
        x = self.act(d["conv1"](d["unpool1"](x)))
        x = self.act(d["conv2"](d["unpool2"](x)))
        return d["conv3"](x)
