"""CCLB-AE: the mesh autoencoder with spectral mesh pooling in a canonical consistent latent
basis (§5.3, Table 5.2).

One model for meshes of any connectivity. The encoder runs four DiffusionNet blocks [SACO22]
(:class:`meshae.nn.diffusionnet.DiffusionNet`, xyz in, ``F`` features per vertex out) on the
input mesh and pools the features into the ``k2``-dimensional CCLB of the collection (eq. 5.15):
``A_i = Ỹ_i^† Φ_i^† F_i``, a ``(k2, F)`` code whatever the mesh (``hr = k2 · F``). The decoder
unpools the code onto the template of the connectivity (eq. 5.16, ``Φ_t Ỹ_t A``), appends the
template's xyz and runs four more DiffusionNet blocks on the template to the reconstructed
xyz. Table 5.2's counts: 466,472 + 466,819 = 933,291 parameters at ``F = 40``.

The collection context (§5.3.2), built once by :meth:`CCLBAutoencoder.setup` from the
training connectivities and cached on disk by content (:mod:`meshae.correspondence.collection`):

* one template per connectivity — the frame the collection gives as its reference
  (:class:`~meshae.models.base.ConnectivityInfo`), normalized like every input;
* functional maps between the templates from unsupervised point-to-point maps (descriptors
  refined by ZoomOut, §5.3.3 — there are no true maps between GALLOP's animals or BEAMS'
  components), a functional-map network over them and its CCLB (Algorithm 1) with
  ``k1 = k2 + 5`` eigenfunctions (Fig. 2.6);
* every frame of a connectivity is attached to its template through the functional map of its
  point-to-point map to it: ``Ỹ_i = C_{t→i} Ỹ_t``, with the identity map within a sequence
  (``maps="supervised"``: the true correspondence) or an unsupervised one (``"unsupervised"``,
  Table 8.8). Its pooling is ``Ỹ_i^† Φ_i^†`` in its own eigenbasis — the authors' treatment of
  a test shape (``DISCO-AE``: ``pinv(C Y_temp) pinv(Φ_i)``), used here for training frames too.

Where this differs from the thesis text or the authors' code (``Fraunhofer-SCAI/DISCO-AE``):

* The functional-map network holds the templates only, not every training shape: frames are
  attached to their template by their (exact, for supervised maps) correspondence. For shapes in
  exact correspondence the CLB of eq. (2.10) satisfies ``C_ti Y_t = Y_i``, which is what the
  attachment sets, so the two constructions agree where the maps are exact; the network stays a
  few nodes however many frames a sequence has.
* ``Φ^†`` is the mass-weighted left inverse ``Φᵀ M`` (area-weighted least squares, independent
  of the sampling density) where the authors take ``np.linalg.pinv(Φ)``; the functional maps are
  mass-weighted in both. With ``k1 = k2 = 1`` the pooling is therefore the *area-weighted* mean
  (Lemma 1 with the mass inner product).
* ``operators="frame"`` (default, the authors'): DiffusionNet operators and eigenbasis of every
  frame, as DiffusionNet prescribes; ``"template"``: every frame of a connectivity uses its
  template's (one eigendecomposition per connectivity instead of per frame: much cheaper on a
  CPU, exact for frames that are isometric to the template).
* Inputs are normalized to unit area and centred by vertex areas frame by frame (§8.1, pyFM's
  ``area_normalize`` + ``center``); the loss is computed in that frame, as the authors do, and
  reconstructions are returned in the frame the inputs came in (the tables' [-1, 1]).
"""

from __future__ import annotations

import logging
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np
import torch

from meshae.geometry.diffusion_operators import DiffusionOperators, diffusion_operators
from meshae.models.base import (ConnectivityInfo, MeshAutoencoder, pack_with_point_and_scale, register_model,
                                unpack_with_point_and_scale)
from meshae.nn.diffusionnet import DiffusionNet
from meshae.nn.losses import distance_matrix_loss

__all__ = ["CCLBAutoencoder", "normalize_unit_area_torch", "distance_matrix_loss"]

log = logging.getLogger(__name__)

OPERATOR_MODES = ("frame", "template")
MAP_MODES = ("supervised", "unsupervised")
ORACLE_PARTS = ("pooling", "targets")
FRAME_CACHE_SIZE = 4096  # per-frame contexts kept in memory (a GALLOP training set is ~100)


def normalize_unit_area_torch(vertices: torch.Tensor, faces: torch.Tensor | np.ndarray) -> tuple[torch.Tensor, tuple[torch.Tensor, torch.Tensor]]:
    """Frames ``(B, n, 3)`` scaled to unit surface area and centred at their vertex-area-weighted
    mean (§8.1); returns the normalized frames and ``(centre (B,1,3), scale (B,1,1))`` with
    ``normalized = (V - c) · s``.

    The statistics come from :func:`meshae.geometry.normalize.normalize_unit_area` (numpy,
    float64) on a detached copy: torch's parallel reductions sum in an order that depends on
    the thread count, and the per-frame operator caches are keyed by the normalized frame's
    bytes, so the same frame must normalize to the same bits in every job.
    """
    from meshae.geometry.normalize import normalize_unit_area

    array = vertices.detach().to("cpu", torch.float64).numpy()
    _, params = normalize_unit_area(array, np.asarray(faces.cpu() if torch.is_tensor(faces) else faces))
    centre = torch.as_tensor(np.asarray(params.center), dtype=vertices.dtype, device=vertices.device).reshape(-1, 1, 3)
    scale = torch.as_tensor(np.asarray(params.scale), dtype=vertices.dtype, device=vertices.device).reshape(-1, 1, 1)
    return (vertices - centre) * scale, (centre, scale)


@dataclass
class _Template:
    """One connectivity's template: normalized xyz, faces, operators and, once the CCLB exists,
    its latent basis ``Ỹ_t (k1, k2)`` and the unpooling ``Φ_t Ỹ_t (n_t, k2)`` (eq. 5.16)."""

    vertices: np.ndarray  # (n, 3) float64, unit area, centred
    faces: np.ndarray
    operators: DiffusionOperators
    latent_basis: np.ndarray | None = None  # Ỹ_t
    torch_operators: Any = None
    torch_template: torch.Tensor | None = None
    unpooling: torch.Tensor | None = None
    device: torch.device = torch.device("cpu")


@dataclass
class _Frame:
    """One input frame's context: its DiffusionNet operators, its pooling ``Ỹ_i^† Φ_i^† (k2, n)``
    (eq. 5.15) and, for unsupervised maps, the p2p map from the template to it."""

    torch_operators: Any
    pooling: torch.Tensor
    p2p: torch.Tensor | None = None  # (n_t,): vertex of the frame matched to each template vertex


@register_model("cclb_ae")
class CCLBAutoencoder(MeshAutoencoder):
    """CCLB autoencoder (§5.3, Table 5.2).

    Args:
        latent_dim: ``hr``; must equal ``k2 · features``.
        features: ``F``, DiffusionNet features per vertex (GALLOP 40, FAUST 22, SYN 3).
        k2: dimension of the CCLB (GALLOP 26, FAUST 45, TRUCK 11, SYN 3); ``k2 = 1`` with
            ``k1 = 1`` is the global-pooling baseline (Lemma 1, §8.2.3).
        k1: functional-map size, ``>= k2``; default ``k2 + 5`` (Fig. 2.6).
        k_eig: eigenpairs of the DiffusionNet operators (128, DiffusionNet's segmentation setting).
        width, n_blocks, mlp_hidden, dropout: DiffusionNet's ``C_width``, blocks per side, MLP
            hidden widths and dropout probability (Table 5.2: 128, 4, [128, 128], none).
        operators: ``"frame"`` or ``"template"`` (module docstring).
        maps: ``"supervised"`` (identity within a sequence) or ``"unsupervised"``.
        lambda_rec: weight of the distance-matrix loss L2 (§5.3.4; the thesis: 10 with
            unsupervised maps, none with true maps).
        loss_vertices: vertices the distance-matrix loss is resampled to (20,000, §5.3.4).
        map_params: settings of the unsupervised maps between the connectivities' templates
            (keyword arguments of :func:`meshae.correspondence.maps.unsupervised_p2p_map`).
        frame_map_params: the same for the maps of frames to their template (``maps="unsupervised"``)
            and of the template to its frames (the pooling's). ``reverse_zoomout`` there applies
            to the frame → template map only: the template → frame map is computed with it off,
            so that with it on both maps of a frame come from a ZoomOut run template → frame.
        oracle_maps: a control of the unsupervised model, not a method: the parts that use the
            true correspondence (the identity within a sequence) in place of the estimated frame
            map — ``"pooling"``: ``Ỹ_i`` of the encoder's spectral pooling (eq. 5.15), the frame's
            way into the CCLB; ``"targets"``: ``Π V`` of the losses L1 and L2 (§5.3.4). One part
            alone says which of the two the estimated maps' cost comes from (Table 8.8).
    """

    per_connectivity = False
    global_embedding = True
    input_kind = "irregular"

    def __init__(self, latent_dim: int, features: int = 40, k2: int = 26, k1: int | None = None, k_eig: int = 128,
                 width: int = 128, n_blocks: int = 4, mlp_hidden: Sequence[int] = (128, 128), dropout: float = 0.0,
                 operators: str = "frame", maps: str = "supervised", lambda_rec: float = 0.0,
                 loss_vertices: int = 20_000, map_params: Mapping[str, Any] | None = None,
                 frame_map_params: Mapping[str, Any] | None = None, oracle_maps: Sequence[str] = ()):
        super().__init__(latent_dim)
        k1 = k2 + 5 if k1 is None else int(k1)
        if k2 < 1 or k1 < k2:
            raise ValueError(f"need 1 <= k2 <= k1, got k2={k2}, k1={k1}")
        if k1 > k_eig:
            raise ValueError(f"k1={k1} functional-map eigenfunctions exceed the k_eig={k_eig} computed")
        if latent_dim != k2 * features:
            raise ValueError(f"latent_dim (hr) must be k2 · F = {k2} · {features} = {k2 * features}, got {latent_dim}")
        if operators not in OPERATOR_MODES or maps not in MAP_MODES:
            raise ValueError(f"operators must be one of {OPERATOR_MODES} and maps one of {MAP_MODES}, "
                             f"got {operators!r}, {maps!r}")
        if maps == "unsupervised" and operators != "frame":
            raise ValueError("unsupervised maps are estimated per frame: they need operators='frame'")
        unknown = sorted(set(oracle_maps) - set(ORACLE_PARTS))
        if unknown or (oracle_maps and maps != "unsupervised"):
            raise ValueError(f"oracle_maps takes parts of {ORACLE_PARTS} and needs maps='unsupervised', "
                             f"got {list(oracle_maps)} with maps={maps!r}")
        self.oracle_maps = tuple(sorted(set(oracle_maps)))
        self.n_features, self.k1, self.k2, self.k_eig = int(features), k1, int(k2), int(k_eig)
        self.operator_mode, self.map_mode = operators, maps
        self.lambda_rec, self.loss_vertices = float(lambda_rec), int(loss_vertices)
        self.map_params = dict(map_params or {})
        self.frame_map_params = dict(frame_map_params or {})
        hidden = [int(h) for h in mlp_hidden]
        self.encoder = DiffusionNet(3, self.n_features, C_width=width, N_block=n_blocks, mlp_hidden_dims=hidden, dropout=dropout)
        self.decoder = DiffusionNet(self.n_features + 3, 3, C_width=width, N_block=n_blocks, mlp_hidden_dims=hidden, dropout=dropout)
        self._templates: dict[str, _Template] = {}
        self._frames: OrderedDict[tuple[str, str], _Frame] = OrderedDict()
        self._faces: dict[str, torch.Tensor] = {}
        self.cclb_keys: list[str] = []  # the connectivities the CCLB was built on (training set)
        self.cclb_eigenvalues: np.ndarray | None = None  # Λ_0 of Algorithm 1
        self.collection_report: dict[str, Any] = {}
        self._saved_bases: dict[str, np.ndarray] = {}  # Ỹ of a loaded state, while its connectivities are re-added

    # ----------------------------------------------------------------- collection context

    def build_context(self, info: ConnectivityInfo) -> None:
        faces = np.asarray(info.faces, dtype=np.int64)
        template = _normalize_numpy(np.asarray(info.template, dtype=np.float64), faces)
        self._templates[info.key] = _Template(template, faces, self._operators(template, faces))
        self._faces[info.key] = torch.as_tensor(faces)
        self._drop_frames(info.key)
        if self.cclb_keys and info.key not in self.cclb_keys:
            self._attach_connectivity(info.key)  # a connectivity the CCLB was not built on (unseen shape)
        elif info.key in self.cclb_keys and self._templates[info.key].latent_basis is None and self._saved_bases:
            self._set_latent_basis(info.key, self._saved_bases[info.key])

    def _operators(self, vertices: np.ndarray, faces: np.ndarray) -> DiffusionOperators:
        return diffusion_operators(vertices, faces, k=self.k_eig)

    def setup(self, train: Mapping[str, torch.Tensor]) -> None:
        """The collection context before training: the CCLB over the training connectivities
        (:meth:`build_cclb`) and the contexts of all training frames (:meth:`prepare_frames`)."""
        self.build_cclb([key for key in self.connectivities if key in train])
        self.prepare_frames(train)

    def build_cclb(self, keys: Sequence[str]) -> dict[str, Any]:
        """Maps between the templates of ``keys``, their functional-map network and CCLB
        (Algorithm 1; cached on disk by content); every other known connectivity is attached to
        it. Returns the report of :func:`meshae.correspondence.collection.collection_cclb`."""
        from meshae.correspondence.collection import collection_cclb

        unknown = sorted(set(keys) - set(self.connectivities))
        if unknown or not keys:
            raise ValueError(f"build_cclb needs known connectivities, got {list(keys)} (known: {sorted(self.connectivities)})")
        result = collection_cclb([self._shape(key) for key in keys], k1=self.k1, k2=self.k2, map_params=self.map_params)
        self.cclb_keys = list(keys)
        self.cclb_eigenvalues = result.eigenvalues
        self.collection_report = result.report
        for key in keys:
            self._set_latent_basis(key, result.latent_bases[key])
        for key in self.connectivities:
            if key not in keys:
                self._attach_connectivity(key)
        return result.report

    @torch.no_grad()
    def prepare_frames(self, frames: Mapping[str, torch.Tensor]) -> int:
        """Contexts (operators, maps, pooling) of frames ``{key: (T, n, 3)}`` given in the tables'
        frame, computed now rather than at their first use; returns how many were built."""
        built = 0
        for key, batch in frames.items():
            inputs, _ = self.normalize(torch.as_tensor(batch, dtype=torch.float32), key)
            before = len(self._frames)
            for frame in inputs:
                self._frame(frame, key)
            built += len(self._frames) - before
        return built

    @torch.no_grad()
    def warm_operators(self, frames: torch.Tensor, key: str) -> int:
        """Compute (into the disk cache) the operators of frames ``(T, n, 3)`` given in the tables'
        frame, as :meth:`_build_frame` will ask for them; no CCLB needed. Returns the count."""
        inputs, _ = self.normalize(torch.as_tensor(frames, dtype=torch.float32), key)
        faces = self._templates[key].faces
        for frame in inputs:
            self._operators(frame.double().cpu().numpy(), faces)
        return int(inputs.shape[0])

    @torch.no_grad()
    def frame_maps(self, frames: torch.Tensor, key: str) -> list[tuple[np.ndarray, np.ndarray]]:
        """The unsupervised frame → template maps of frames ``(T, n, 3)`` of one sequence (the
        disk-cached ones training uses): per frame its normalized vertices ``(n, 3)`` and ``p2p``,
        one frame vertex per template vertex."""
        from meshae.correspondence.collection import template_map

        inputs, _ = self.normalize(torch.as_tensor(frames, dtype=torch.float32), key)
        faces = self._templates[key].faces
        maps = []
        for frame in inputs:
            vertices = frame.double().cpu().numpy()
            shape = self._shape(key, vertices, self._operators(vertices, faces))
            maps.append((vertices, template_map(shape, self._shape(key), self.frame_map_params)))
        return maps

    def frame_map_errors(self, frames: torch.Tensor, key: str, n_samples: int = 500) -> dict[str, float]:
        """Quality of the unsupervised frame → template maps of frames ``(T, n, 3)`` of one sequence
        against the true identity: mean geodesic error normalized by ``sqrt(area)`` (§5.3.3), its
        maximum, and each frame's (``per_frame``, in frame order: a bad frame shows by its index)."""
        from meshae.correspondence.maps import geodesic_map_error

        faces = self._templates[key].faces
        errors = [geodesic_map_error(vertices, faces, p2p, np.arange(vertices.shape[0]), n_samples=n_samples)
                  for vertices, p2p in self.frame_maps(frames, key)]
        return {"mean": float(np.mean(errors)), "max": float(np.max(errors)), "frames": len(errors),
                "per_frame": [round(float(error), 5) for error in errors]}

    def _set_latent_basis(self, key: str, latent_basis: np.ndarray) -> None:
        template = self._templates[key]
        template.latent_basis = np.asarray(latent_basis, dtype=np.float64)
        template.unpooling = None  # rebuilt on the device at the next use
        self._drop_frames(key)

    def _attach_connectivity(self, key: str) -> None:
        """Ỹ of a connectivity outside the CCLB: ``C_{r→key} Ỹ_r`` from an unsupervised map to the
        first CCLB template ``r`` (the authors' ``extend_FMN_by_p2p``, §5.3.2)."""
        from meshae.correspondence.collection import attach_to_reference

        reference = self.cclb_keys[0]
        latent_basis = attach_to_reference(self._shape(reference), self._templates[reference].latent_basis,
                                           self._shape(key), k1=self.k1, map_params=self.map_params)
        self._set_latent_basis(key, latent_basis)

    def _shape(self, key: str, vertices: np.ndarray | None = None, operators: DiffusionOperators | None = None):
        """A template (or, given its vertices and operators, a frame) as the correspondence layer sees it."""
        from meshae.correspondence.collection import CollectionShape
        from meshae.geometry.spectral import SpectralBasis

        template = self._templates[key]
        vertices = template.vertices if vertices is None else vertices
        ops = template.operators if operators is None else operators
        return CollectionShape(key, vertices, template.faces, SpectralBasis(ops.evals, ops.evecs, ops.mass))

    def _drop_frames(self, key: str) -> None:
        for cached in [cached for cached in self._frames if cached[0] == key]:
            del self._frames[cached]

    def get_extra_state(self) -> dict[str, Any]:
        state = super().get_extra_state()
        state["cclb_keys"] = list(self.cclb_keys)
        state["latent_bases"] = {key: torch.as_tensor(self._templates[key].latent_basis)
                                 for key in self.cclb_keys}
        if self.cclb_eigenvalues is not None:
            state["cclb_eigenvalues"] = torch.as_tensor(self.cclb_eigenvalues)
        return state

    def set_extra_state(self, state: Mapping[str, Any]) -> None:
        self.cclb_keys = list(state.get("cclb_keys", []))
        self._saved_bases = {key: value.numpy() for key, value in state.get("latent_bases", {}).items()}
        eigenvalues = state.get("cclb_eigenvalues")
        self.cclb_eigenvalues = None if eigenvalues is None else eigenvalues.numpy()
        self._templates, self._frames = {}, OrderedDict()
        # the CCLB connectivities first: the others are attached to the first of them
        entries = sorted(state.get("connectivities", []), key=lambda entry: entry["key"] not in self.cclb_keys)
        super().set_extra_state({"connectivities": entries})
        self._saved_bases = {}

    # ----------------------------------------------------------------- per-frame contexts

    def _template(self, key: str, device: torch.device) -> _Template:
        from meshae.correspondence.pooling import unpooling_matrix

        template = self._templates[key]
        if template.latent_basis is None:
            raise RuntimeError(f"{type(self).__name__}: connectivity {key!r} has no CCLB yet; "
                               "train the model (setup) or load a trained one")
        if template.unpooling is None or template.device != device:
            ops = template.operators
            template.torch_operators = ops.to_torch(device)
            template.torch_template = torch.as_tensor(template.vertices, dtype=torch.float32, device=device)
            unpooling = unpooling_matrix(template.latent_basis, self._shape(key).basis)  # Φ_t Ỹ_t, eq. (5.16)
            template.unpooling = torch.as_tensor(unpooling, dtype=torch.float32, device=device)
            template.device = device
        return template

    def _frame(self, frame: torch.Tensor, key: str) -> _Frame:
        """The context of one normalized frame ``(n, 3)``, cached in memory by content."""
        template = self._template(key, frame.device)
        if self.operator_mode == "template":
            cache_key = (key, "template")
        else:
            cache_key = (key, _frame_hash(frame))
        cached = self._frames.get(cache_key)
        if cached is not None:
            self._frames.move_to_end(cache_key)
            return cached
        context = self._build_frame(frame, key, template)
        self._frames[cache_key] = context
        if len(self._frames) > FRAME_CACHE_SIZE:
            self._frames.popitem(last=False)
        return context

    @property
    def _pooling_map_params(self) -> dict[str, Any]:
        """Settings of the pooling's template → frame maps: ``frame_map_params`` with
        ``reverse_zoomout`` off (its ZoomOut already runs template → frame; see ``__init__``)."""
        return {**self.frame_map_params, "reverse_zoomout": False}

    def _frame_geometry(self, frame: torch.Tensor, template: _Template) -> tuple[DiffusionOperators, np.ndarray]:
        """The operators and vertices a normalized frame's context is built on."""
        if self.operator_mode == "template":
            return template.operators, template.vertices
        vertices = frame.detach().double().cpu().numpy()
        return self._operators(vertices, template.faces), vertices

    def warm_pooling_maps(self, frames: torch.Tensor, key: str) -> int:
        """Compute (into the disk cache) the pooling's template → frame maps of frames ``(T, n, 3)``
        of one sequence, so that training finds them (``maps="unsupervised"``, the encoder's
        pooling on estimated maps); returns how many maps it looked up."""
        from meshae.correspondence.collection import template_map

        if self.map_mode != "unsupervised" or "pooling" in self.oracle_maps:
            return 0
        inputs, _ = self.normalize(torch.as_tensor(frames, dtype=torch.float32), key)
        template = self._templates[key]  # the maps need no CCLB: this runs before basis_step
        for frame in inputs:
            ops, vertices = self._frame_geometry(frame, template)
            template_map(self._shape(key), self._shape(key, vertices, ops), self._pooling_map_params)
        return int(inputs.shape[0])

    def _build_frame(self, frame: torch.Tensor, key: str, template: _Template) -> _Frame:
        from meshae.correspondence.collection import frame_latent_basis, template_map
        from meshae.correspondence.pooling import pooling_matrix

        device = frame.device
        ops, vertices = self._frame_geometry(frame, template)
        frame_shape = self._shape(key, vertices, ops)
        pooling_maps = "supervised" if "pooling" in self.oracle_maps else self.map_mode
        latent_basis = frame_latent_basis(self._shape(key), template.latent_basis, frame_shape, self.k1,
                                          maps=pooling_maps, map_params=self._pooling_map_params)
        p2p = None  # true maps: the loss compares vertex by vertex
        if self.map_mode == "unsupervised":  # Π V of the losses: the map frame → template
            p2p = (np.arange(vertices.shape[0]) if "targets" in self.oracle_maps
                   else template_map(frame_shape, self._shape(key), self.frame_map_params))
        pooling = pooling_matrix(latent_basis, frame_shape.basis)  # Ỹ_i^† Φ_i^T M_i, eq. (5.15)
        return _Frame(torch_operators=ops.to_torch(device) if self.operator_mode == "frame" else template.torch_operators,
                      pooling=torch.as_tensor(pooling, dtype=torch.float32, device=device),
                      p2p=None if p2p is None else torch.as_tensor(p2p, dtype=torch.long, device=device))

    # ----------------------------------------------------------------- the autoencoder

    def normalize(self, vertices, key=None):
        faces = self._faces[self._key(key)].to(vertices.device)
        return normalize_unit_area_torch(vertices, faces)

    def denormalize(self, output, state, key=None):
        centre, scale = state
        return output / scale + centre

    def pack_features(self, latent, state, key=None):
        """One unit: the code, then the frame's centre (3) and scale (1)."""
        return pack_with_point_and_scale(latent, state)

    def unpack_features(self, features, key=None):
        return unpack_with_point_and_scale(features)

    def pool(self, inputs: torch.Tensor, key: str) -> torch.Tensor:
        """Encoder features pooled into the CCLB, ``(B, k2, F)`` (eq. 5.15)."""
        key = self._key(key)
        if self.operator_mode == "template":
            context = self._frame(inputs[0], key)
            return context.pooling @ self.encoder(inputs, context.torch_operators)
        pooled = []
        for frame in inputs:  # each frame has its own operators
            context = self._frame(frame, key)
            pooled.append(context.pooling @ self.encoder(frame.unsqueeze(0), context.torch_operators)[0])
        return torch.stack(pooled)

    def encode(self, inputs, key=None):
        return self.pool(inputs, key).reshape(inputs.shape[0], -1)

    def decode(self, latent, key=None):
        key = self._key(key)
        template = self._template(key, latent.device)
        code = latent.reshape(latent.shape[0], self.k2, self.n_features)
        unpooled = template.unpooling @ code  # (B, n_t, F), eq. (5.16)
        xyz = template.torch_template.expand(latent.shape[0], -1, -1)
        return self.decoder(torch.cat([unpooled, xyz], dim=-1), template.torch_operators)

    def training_loss(self, vertices, key=None):
        """L = L1 + λ_rec L2 (§5.3.4) in the unit-area frame: L1 the mean over the template's
        vertices of the squared distance to ``Π V`` (the input carried to the template by the p2p
        map; the identity for supervised maps), L2 :func:`distance_matrix_loss`."""
        inputs, _ = self.normalize(vertices, key)
        reconstruction = self.decode(self.encode(inputs, key), key)
        if self.map_mode == "unsupervised":
            target = torch.stack([frame[self._frame(frame, key).p2p] for frame in inputs])
        else:
            target = inputs
        loss = torch.mean(torch.sum((reconstruction - target) ** 2, dim=-1))
        if self.lambda_rec > 0:
            loss = loss + self.lambda_rec * distance_matrix_loss(target, reconstruction, self.loss_vertices)
        return loss


def _normalize_numpy(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    from meshae.geometry.normalize import normalize_unit_area

    return normalize_unit_area(vertices, faces)[0]


def _frame_hash(frame: torch.Tensor) -> str:
    from meshae.utils.cache import content_hash

    return content_hash(frame.detach().to(torch.float32).cpu().numpy())
