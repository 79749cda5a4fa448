"""Patch PCA: the linear counterpart of CoSMA (§5.2) — one PCA for the patches of all shapes.

Every SR mesh of level ``rl`` is cut into its regular patches (one per base face,
:mod:`meshae.patches`); each patch is translated to zero mean (§8.4: the patch centres are kept
to reassemble) and flattened to ``3P`` values in its grid order. One PCA with ``hr_p``
components (``latent_dim``, 10 as CoSMA's Table 5.1) is fitted in closed form on the centred
training patches of all connectivities together; a shape's embedding is the concatenation of its
patch codes, ``hr = hr_p × #patches`` (§5.2.4). Decoding maps each code back to a patch, adds the
patch's centre and averages the copies of vertices shared by neighbouring patches.

None of the thesis's tables has this model: it tells whether CoSMA's nonlinear patch
autoencoders earn their cost over the best linear map with the same patch-wise sharing.
Patches are taken in the orientation of their base face; the rotation augmentation and the
padding of CoSMA do not apply to a PCA.
"""

from __future__ import annotations

from typing import Mapping

import torch

from meshae.models.base import ConnectivityInfo, MeshAutoencoder, register_model
from meshae.models.baselines.pca import PrincipalBasis
from meshae.patches import assemble_patches, centre_patches, extract_patches, patch_multiplicity

__all__ = ["PatchModel", "PatchTables", "PatchPCA"]


class PatchModel(MeshAutoencoder):
    """Base of the joint models on SR patches: the patch tables of every connectivity (its
    context), patch extraction with centring (the model's input normalization, §8.4) and
    reassembly. Subclasses map centred patches ``(B, nb, P, 3)`` to codes and back.

    Args:
        latent_dim: ``hr_p``, code size per patch.
        level: SR refinement level of the patches (4 as the thesis's CoSMA; checked against
            every connectivity).
        patches_per_batch: training batches of about this many patches (:meth:`frames_per_batch`);
            None: ``train.batch_size`` frames.
    """

    per_connectivity = False
    input_kind = "semiregular"

    def __init__(self, latent_dim: int, level: int = 4, patches_per_batch: int | None = None):
        super().__init__(latent_dim)
        if patches_per_batch is not None and patches_per_batch < 1:
            raise ValueError(f"patches_per_batch must be positive or None, got {patches_per_batch}")
        self.patches_per_batch = None if patches_per_batch is None else int(patches_per_batch)
        self.level = int(level)
        side = 2**self.level
        self.patch_size = (side + 1) * (side + 2) // 2
        if self.latent_dim > 3 * self.patch_size:
            raise ValueError(f"latent_dim (hr_p) = {self.latent_dim} exceeds the {3 * self.patch_size} "
                             f"coordinates of a level-{level} patch")
        self._tables: dict[str, PatchTables] = {}

    def build_context(self, info: ConnectivityInfo) -> None:
        if info.level != self.level:
            raise ValueError(f"{type(self).__name__}(level={self.level}): connectivity {info.key!r} is an SR mesh "
                             f"of level {info.level}")
        self._tables[info.key] = PatchTables(info.patch_vertices, info.n_vertices)

    def frames_per_batch(self, key: str, batch_size: int) -> int:
        """With ``patches_per_batch`` set, as many frames as hold about that many patches (at
        least one): a batch of the authors' CoSMA is 100 patches of any shapes, and a frame of a
        large connectivity holds hundreds of them."""
        if self.patches_per_batch is None:
            return int(batch_size)
        n_patches = int(self._tables[self._key(key)].patches.shape[0])
        return max(1, int(round(self.patches_per_batch / n_patches)))

    def _table(self, key: str, device: torch.device) -> "PatchTables":
        return self._tables[self._key(key)].to(device)

    def normalize(self, vertices, key=None):
        """Patches of the mesh, each translated to zero mean; the state is the patch centres."""
        patches = extract_patches(vertices, self._table(key, vertices.device).patches)
        return centre_patches(patches)

    def denormalize(self, output, state, key=None):
        tables = self._table(key, output.device)
        return assemble_patches(output + state, tables.patches, tables.n_vertices, counts=tables.multiplicity)

    def pack_features(self, latent, state, key=None):
        """Per patch: its code ``hr_p`` and its centre (3), ``(B, nb, hr_p + 3)``."""
        codes = latent.reshape(latent.shape[0], -1, self.latent_dim)
        return torch.cat([codes, state.reshape(codes.shape[0], codes.shape[1], 3)], dim=-1)

    def unpack_features(self, features, key=None):
        codes, centres = features[..., : self.latent_dim], features[..., self.latent_dim :]
        return codes.reshape(features.shape[0], -1), centres.unsqueeze(2)


class PatchTables:
    """One connectivity's patch table and the multiplicity of its vertices (copies in patches),
    built once and kept per device."""

    def __init__(self, patch_vertices, n_vertices: int):
        self.patches = torch.as_tensor(patch_vertices, dtype=torch.long)
        self.n_vertices = int(n_vertices)
        self.multiplicity = patch_multiplicity(self.patches, self.n_vertices)

    def to(self, device: torch.device) -> "PatchTables":
        if self.patches.device != device:
            self.patches, self.multiplicity = self.patches.to(device), self.multiplicity.to(device)
        return self


@register_model("patch_pca")
class PatchPCA(PatchModel):
    """Joint closed-form patch autoencoder on SR meshes (arguments of :class:`PatchModel`)."""

    closed_form = True

    def __init__(self, latent_dim: int, level: int = 4):
        super().__init__(latent_dim, level)
        self.basis = PrincipalBasis(3 * self.patch_size, self.latent_dim)

    @property
    def components(self) -> torch.Tensor:
        return self.basis.components

    def fit(self, train: Mapping[str, torch.Tensor]) -> None:
        """Mean and leading ``hr_p`` right singular vectors of all centred training patches."""
        rows = []
        for key, frames in train.items():
            self.check_input(frames, key)
            patches, _ = self.normalize(frames, key)
            rows.append(patches.reshape(-1, 3 * self.patch_size))
        self.basis.fit(torch.cat(rows), "PatchPCA latent_dim (hr_p)")

    def encode(self, inputs: torch.Tensor, key: str | None = None) -> torch.Tensor:
        """Centred patches ``(B, nb, P, 3)`` → concatenated patch codes ``(B, nb · hr_p)``."""
        self.basis._require_fit(type(self).__name__)
        codes = self.basis.project(inputs.reshape(*inputs.shape[:2], -1))
        return codes.reshape(inputs.shape[0], -1)

    def decode(self, latent: torch.Tensor, key: str | None = None) -> torch.Tensor:
        """Concatenated codes ``(B, nb · hr_p)`` → centred patches ``(B, nb, P, 3)``."""
        self.basis._require_fit(type(self).__name__)
        flat = self.basis.expand(latent.reshape(latent.shape[0], -1, self.latent_dim))
        return flat.reshape(*flat.shape[:2], self.patch_size, 3)
