"""The interface every mesh autoencoder implements (§3.3, eq. (3.9)), for one connectivity or
for a whole collection of connectivities (§5.2, §5.3).

An autoencoder maps the vertex positions ``V`` of a mesh, ``(B, n, 3)``, through an encoder
``en`` to a hidden representation ``h`` and back through a decoder ``de``:
``f(V) = de(en(V)) ≈ V``. :class:`MeshAutoencoder` fixes the method names the shared training
loop (:mod:`meshae.training`) and the evaluation (:mod:`meshae.studies.reconstruction`) call.

Two kinds of model share it:

* **per-connectivity** models (the thesis's baselines, §8.1; PCA, the FC-AE): one instance per
  connectivity, built for its ``n_vertices``;
* **joint** models (CoSMA, CCLB-AE, patch PCA): one instance for all connectivities. Each
  connectivity is announced once with :meth:`MeshAutoencoder.add_connectivity` and a
  :class:`ConnectivityInfo` (its mesh, no frames); the model builds whatever context it needs
  from it (CoSMA: padded patch index tables; CCLB-AE: operators and maps to the template). Every
  call that touches frames names the connectivity by its ``key``. The infos are saved with the
  state dict (``get_extra_state``), and the context is rebuilt from them on load, so a loaded
  model reconstructs without its training data; a connectivity it never saw (an unseen shape,
  another dataset) can be added at test time.

A model also owns its *input normalization* (§8.1): :meth:`normalize` maps the frames it is
given (the tables' [-1, 1] frame) to what the network sees — whole-mesh zero mean and unit
standard deviation for the baselines, patch centring for CoSMA, unit area for the CCLB-AE — and
returns the state :meth:`denormalize` needs to undo it, so that ``forward`` reconstructs in the
frame it was given and RecErr (eq. 8.1) is measured there.

Models know no files and no configs: they are plain ``torch.nn.Module`` objects built from
keyword arguments; the run layer turns a config into those arguments.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Mapping

import numpy as np
import torch
from torch import nn

__all__ = ["MeshAutoencoder", "ConnectivityInfo", "INPUT_KINDS", "LOSS_KINDS", "MODEL_REGISTRY", "register_model", "model_class", "build_model"]

INPUT_KINDS = ("irregular", "semiregular")
LOSS_KINDS = ("mse", "l1")  # training losses of MeshAutoencoder.loss


@dataclass(eq=False)
class ConnectivityInfo:
    """What a model may know of one connectivity: its mesh, never its frames.

    Attributes:
        key: the name the model knows it by (the sequence name: ``"horse"``, ``"rail_left"``).
        faces: ``(m, 3)`` faces of the mesh the model takes as input (the SR mesh for
            ``input_kind == "semiregular"``).
        template: ``(n, 3)`` positions of a reference frame (template / rest pose), in the
            frame the model is given its inputs.
        patch_vertices: ``(nb, P)`` SR patch table (vertex of grid point ``(i, j)`` of every
            base face, :mod:`meshae.remesh.subdivide`), SR inputs only.
        level: SR refinement level ``rl`` of ``patch_vertices`` (SR inputs only).
    """

    key: str
    faces: np.ndarray
    template: np.ndarray
    patch_vertices: np.ndarray | None = None
    level: int | None = None

    @property
    def n_vertices(self) -> int:
        return int(np.asarray(self.template).shape[0])

    def to_state(self) -> dict[str, Any]:
        """Tensors and plain values only (``torch.load(weights_only=True)`` reads them back)."""
        state: dict[str, Any] = {
            "key": self.key,
            "faces": torch.as_tensor(np.asarray(self.faces, dtype=np.int64)),
            "template": torch.as_tensor(np.asarray(self.template, dtype=np.float32)),
        }
        if self.patch_vertices is not None:
            state["patch_vertices"] = torch.as_tensor(np.asarray(self.patch_vertices, dtype=np.int64))
            state["level"] = int(self.level)
        return state

    @classmethod
    def from_state(cls, state: Mapping[str, Any]) -> "ConnectivityInfo":
        patches = state.get("patch_vertices")
        return cls(
            key=str(state["key"]), faces=state["faces"].numpy(), template=state["template"].numpy(),
            patch_vertices=None if patches is None else patches.numpy(),
            level=None if patches is None else int(state["level"]),
        )


class MeshAutoencoder(nn.Module):
    """Base class: ``encode (B, n, 3) -> (B, hr)``, ``decode (B, hr) -> (B, n, 3)``, per connectivity ``key``.

    Class attributes:
        closed_form: the model is fitted by :meth:`fit` (e.g. PCA through an SVD) instead of
            by gradient descent; the training loop then calls ``fit`` once.
        per_connectivity: the model handles meshes of one connectivity only, so a dataset of
            several connectivities (GALLOP animals, BEAMS components) gets one model per
            connectivity — as the thesis does for its baselines (§8.1). False: one model for
            the whole collection (joint training over all connectivities).
        global_embedding: a joint model whose code is one vector per shape in a space shared by
            all connectivities (the CCLB-AE), so sequences of different meshes can be compared
            in it (Fig. 8.21); patch models have one code per patch instead.
        input_kind: ``"irregular"`` (the meshes as given) or ``"semiregular"`` (the SR remeshing
            of each connectivity; the reconstruction is carried back to the irregular mesh
            through the parametrization for RecErr, §8.2).
    """

    closed_form: ClassVar[bool] = False
    per_connectivity: ClassVar[bool] = True
    global_embedding: ClassVar[bool] = False
    input_kind: ClassVar[str] = "irregular"
    loss_kind: str = "mse"  # see :meth:`loss`

    def __init__(self, latent_dim: int, n_vertices: int | None = None):
        super().__init__()
        if latent_dim < 1:
            raise ValueError(f"latent_dim (hr) must be positive, got {latent_dim}")
        if self.per_connectivity and (n_vertices is None or n_vertices < 1):
            raise ValueError(f"{type(self).__name__} handles one connectivity: n_vertices must be positive, got {n_vertices}")
        self.n_vertices = None if n_vertices is None else int(n_vertices)
        self.latent_dim = int(latent_dim)
        self.connectivities: dict[str, ConnectivityInfo] = {}

    # ----------------------------------------------------------------- connectivities (context)

    def add_connectivity(self, info: ConnectivityInfo) -> None:
        """Announce one connectivity (its mesh only); joint models build their context here.

        Per-connectivity models accept only meshes of their ``n_vertices``. Adding a key again
        replaces its context.
        """
        if self.per_connectivity and info.n_vertices != self.n_vertices:
            raise ValueError(f"{type(self).__name__} was built for {self.n_vertices} vertices; "
                             f"connectivity {info.key!r} has {info.n_vertices}")
        if self.input_kind == "semiregular" and info.patch_vertices is None:
            raise ValueError(f"{type(self).__name__} takes semi-regular meshes; connectivity {info.key!r} has no patch table")
        self.connectivities[info.key] = info
        self.build_context(info)

    def build_context(self, info: ConnectivityInfo) -> None:
        """Hook: the model's context for one connectivity (index tables, operators, ...)."""

    def get_extra_state(self) -> dict[str, Any]:
        return {"connectivities": [info.to_state() for info in self.connectivities.values()]}

    def set_extra_state(self, state: Mapping[str, Any]) -> None:
        self.connectivities = {}
        for entry in state.get("connectivities", []):
            self.add_connectivity(ConnectivityInfo.from_state(entry))

    def _key(self, key: str | None) -> str | None:
        if self.per_connectivity:
            return key
        if key not in self.connectivities:
            raise KeyError(f"{type(self).__name__} does not know connectivity {key!r}; known: {sorted(self.connectivities)} "
                           "(add it with add_connectivity)")
        return key

    # ----------------------------------------------------------------- the autoencoder

    def normalize(self, vertices: torch.Tensor, key: str | None = None) -> tuple[torch.Tensor, Any]:
        """The model's own input normalization (§8.1) and the state that undoes it (default: none)."""
        return vertices, None

    def denormalize(self, output: torch.Tensor, state: Any, key: str | None = None) -> torch.Tensor:
        """Undo :meth:`normalize` on the decoder's output (default: identity)."""
        return output

    def encode(self, inputs: torch.Tensor, key: str | None = None) -> torch.Tensor:  # pragma: no cover - abstract
        raise NotImplementedError

    def decode(self, latent: torch.Tensor, key: str | None = None) -> torch.Tensor:  # pragma: no cover - abstract
        raise NotImplementedError

    def embed(self, vertices: torch.Tensor, key: str | None = None) -> torch.Tensor:
        """``en`` of eq. (3.9) on frames in the tables' frame: the hidden representation."""
        self.check_input(vertices, key)
        inputs, _ = self.normalize(vertices, key)
        return self.encode(inputs, key)

    def autoencode(self, vertices: torch.Tensor, key: str | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """``(de(en(V)), en(V))``: the reconstruction in the frame ``vertices`` were given in, and
        the hidden representation it came from."""
        self.check_input(vertices, key)
        inputs, state = self.normalize(vertices, key)
        latent = self.encode(inputs, key)
        return self.denormalize(self.decode(latent, key), state, key), latent

    def features(self, vertices: torch.Tensor, key: str | None = None) -> torch.Tensor:
        """The state of each shape in the embedding space, ``(B, U, D)``: the hidden representation
        per unit (one unit for a global code; one per patch for a patch model) followed by what
        decoding needs besides it (the normalization state, e.g. the patch centres of §8.4).
        The time-series study of §9.2 evolves these; :meth:`decode_features` inverts them, so
        ``decode_features(features(V)) == de(en(V))``."""
        self.check_input(vertices, key)
        inputs, state = self.normalize(vertices, key)
        return self.pack_features(self.encode(inputs, key), state, key)

    def decode_features(self, features: torch.Tensor, key: str | None = None) -> torch.Tensor:
        """Meshes ``(B, n, 3)`` in the tables' frame from features ``(B, U, D)`` (:meth:`features`)."""
        latent, state = self.unpack_features(features, key)
        return self.denormalize(self.decode(latent, key), state, key)

    def pack_features(self, latent: torch.Tensor, state: Any, key: str | None = None) -> torch.Tensor:
        """Hook: latent ``(B, hr)`` and normalization state → ``(B, U, D)``; default one unit and
        no state (a model with a normalization state overrides this and :meth:`unpack_features`)."""
        if state is not None:
            raise NotImplementedError(f"{type(self).__name__} has a normalization state but no pack_features")
        return latent.reshape(latent.shape[0], 1, -1)

    def unpack_features(self, features: torch.Tensor, key: str | None = None) -> tuple[torch.Tensor, Any]:
        """Hook: the inverse of :meth:`pack_features`."""
        return features.reshape(features.shape[0], -1), None

    def forward(self, vertices: torch.Tensor, key: str | None = None) -> torch.Tensor:
        """Reconstruction ``de(en(V))`` of eq. (3.9), in the frame ``vertices`` were given in."""
        return self.autoencode(vertices, key)[0]

    def loss(self, vertices: torch.Tensor, reconstruction: torch.Tensor, key: str | None = None) -> torch.Tensor:
        """Training loss: by default the vertex-wise mean squared error d_V of eq. (2.3) — the mean
        over vertices of the squared Euclidean distance — averaged over the batch; with
        ``loss_kind == "l1"`` the mean absolute coordinate error that CoMA [RBSB18] and
        Neural3DMM [BBP+19] train with (:meth:`set_loss_kind`)."""
        if self.loss_kind == "l1":
            return torch.mean(torch.abs(reconstruction - vertices))
        return torch.mean(torch.sum((reconstruction - vertices) ** 2, dim=-1))

    def set_loss_kind(self, kind: str) -> None:
        """Choose the training loss of :meth:`loss`: ``"mse"`` (eq. 2.3) or ``"l1"``."""
        if kind not in LOSS_KINDS:
            raise ValueError(f"{type(self).__name__}: loss must be one of {LOSS_KINDS}, got {kind!r}")
        self.loss_kind = kind

    def augment(self, vertices: torch.Tensor, key: str | None = None) -> torch.Tensor:
        """Hook: training-time augmentation of a batch (CoSMA rotates patches); default none.
        Random draws must use torch's global RNG, which the training checkpoint restores."""
        return vertices

    def training_loss(self, vertices: torch.Tensor, key: str | None = None) -> torch.Tensor:
        """The loss of one training batch of connectivity ``key`` (augmentation included)."""
        batch = self.augment(vertices, key)
        return self.loss(batch, self(batch, key), key)

    def frames_per_batch(self, key: str, batch_size: int) -> int:
        """Hook: frames of connectivity ``key`` in one training batch (default ``train.batch_size``;
        patch models count patches instead, :class:`meshae.models.patch_pca.PatchModel`)."""
        return int(batch_size)

    def passes_per_epoch(self) -> int:
        """Hook: passes over the training frames per epoch (CoSMA: one per patch rotation)."""
        return 1

    def setup(self, train: Mapping[str, torch.Tensor]) -> None:
        """Hook called once with all training frames ``{key: (T_k, n_k, 3)}`` before training."""

    def fit(self, train: Mapping[str, torch.Tensor]) -> None:
        """Closed-form fit on all training frames ``{key: (T_k, n_k, 3)}``; ``closed_form`` models only."""
        raise NotImplementedError(f"{type(self).__name__} is trained by gradient descent, not fit()")

    def check_input(self, vertices: torch.Tensor, key: str | None = None) -> None:
        """Raise a ValueError naming the expected layout when ``vertices`` do not fit the model."""
        if self.per_connectivity:
            expected = self.n_vertices
        else:
            expected = self.connectivities[self._key(key)].n_vertices
        if vertices.ndim != 3 or vertices.shape[1:] != (expected, 3):
            raise ValueError(
                f"{type(self).__name__} expects vertices of shape (B, {expected}, 3)"
                f"{'' if key is None else f' for {key!r}'}, got {tuple(vertices.shape)}"
            )

    @staticmethod
    def single(train: Mapping[str, torch.Tensor] | torch.Tensor) -> torch.Tensor:
        """The frames of a per-connectivity model's one connectivity (a mapping or the tensor)."""
        if torch.is_tensor(train):
            return train
        if len(train) != 1:
            raise ValueError(f"a per-connectivity model trains on one connectivity, got {sorted(train)}")
        return next(iter(train.values()))


def pack_with_point_and_scale(latent: torch.Tensor, state: tuple[torch.Tensor, torch.Tensor]) -> torch.Tensor:
    """One unit ``(B, 1, hr + 4)``: the code, then a per-mesh point (3) and scale (1) — the
    normalization state of the whole-mesh normalizations (mean and std, centre and area scale)."""
    point, scale = state
    return torch.cat([latent, point.reshape(-1, 3), scale.reshape(-1, 1)], dim=-1).unsqueeze(1)


def unpack_with_point_and_scale(features: torch.Tensor) -> tuple[torch.Tensor, tuple[torch.Tensor, torch.Tensor]]:
    """The inverse of :func:`pack_with_point_and_scale`: ``(latent, (point (B,1,3), scale (B,1,1)))``."""
    flat = features.reshape(features.shape[0], -1)
    return flat[:, :-4], (flat[:, -4:-1].unsqueeze(1), flat[:, -1:].unsqueeze(1))


MODEL_REGISTRY: dict[str, type[MeshAutoencoder]] = {}


def register_model(name: str):
    """Class decorator: make a model buildable by name (:func:`build_model`)."""

    def decorate(cls: type[MeshAutoencoder]) -> type[MeshAutoencoder]:
        if name in MODEL_REGISTRY and MODEL_REGISTRY[name] is not cls:
            raise ValueError(f"model name {name!r} is already registered to {MODEL_REGISTRY[name].__name__}")
        if cls.input_kind not in INPUT_KINDS:
            raise ValueError(f"{cls.__name__}.input_kind must be one of {INPUT_KINDS}, got {cls.input_kind!r}")
        MODEL_REGISTRY[name] = cls
        cls.registry_name = name
        return cls

    return decorate


def model_class(name: str) -> type[MeshAutoencoder]:
    """The registered class of ``name``; unknown names list the known ones."""
    import meshae.models  # noqa: F401  (registers the built-in models)

    if name not in MODEL_REGISTRY:
        raise ValueError(f"unknown model {name!r}; known models: {sorted(MODEL_REGISTRY)}")
    return MODEL_REGISTRY[name]


def build_model(name: str, n_vertices: int | None, latent_dim: int, **params) -> MeshAutoencoder:
    """Instantiate a registered model; ``n_vertices`` is that of a per-connectivity model's one
    connectivity and ignored (pass None) for a joint model."""
    cls = model_class(name)
    if cls.per_connectivity:
        model = cls(n_vertices=n_vertices, latent_dim=latent_dim, **params)
    else:
        model = cls(latent_dim=latent_dim, **params)
    # what rebuilds the same module from a saved state dict (see meshae.training.bundle)
    model.build_spec = {"name": name, "n_vertices": int(n_vertices) if cls.per_connectivity else None,
                        "latent_dim": int(latent_dim), "params": dict(params)}
    return model
