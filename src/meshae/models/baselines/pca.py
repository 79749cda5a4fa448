"""PCA as a linear mesh autoencoder (§3.3: "the linear Principal Component Analysis").

The encoder projects the flattened, mean-centred vertex positions onto the leading ``hr``
principal directions of the training frames; the decoder maps back:
``h = W^T (x - mu)``, ``x_rec = mu + W h`` with ``x = vec(V) in R^{3n}``. ``W`` holds the
first ``hr`` right singular vectors of the centred training matrix (``torch.linalg.svd``), the
closed-form minimizer of the squared reconstruction error over rank-``hr`` linear maps
(Eckart–Young). One model per connectivity, like every baseline in §8.1.
"""

from __future__ import annotations

import torch

from meshae.models.base import MeshAutoencoder, register_model

__all__ = ["PCAAutoencoder"]


@register_model("pca")
class PCAAutoencoder(MeshAutoencoder):
    """Linear autoencoder fitted in closed form through an SVD.

    Args:
        n_vertices: ``n`` of the connectivity.
        latent_dim: ``hr``, the number of principal components; at most
            ``min(#training frames, 3n)`` (checked in :meth:`fit`).
    """

    closed_form = True

    def __init__(self, n_vertices: int, latent_dim: int):
        super().__init__(latent_dim, n_vertices)
        dim = 3 * self.n_vertices
        self.register_buffer("mean", torch.zeros(dim, dtype=torch.float64))
        self.register_buffer("components", torch.zeros(self.latent_dim, dim, dtype=torch.float64))
        self.register_buffer("singular_values", torch.zeros(self.latent_dim, dtype=torch.float64))
        self.register_buffer("fitted", torch.zeros((), dtype=torch.bool))

    def fit(self, train) -> None:
        """Mean and leading ``hr`` right singular vectors of the centred training frames."""
        train_vertices = self.single(train)
        self.check_input(train_vertices)
        n_frames, dim = train_vertices.shape[0], 3 * self.n_vertices
        max_rank = min(n_frames, dim)
        if self.latent_dim > max_rank:
            raise ValueError(
                f"PCA latent_dim (hr) = {self.latent_dim} exceeds the {max_rank} components that "
                f"{n_frames} training frames of {self.n_vertices} vertices allow; lower model.latent_dim"
            )
        data = train_vertices.reshape(n_frames, dim).to(torch.float64)
        mean = data.mean(dim=0)
        _, singular_values, vh = torch.linalg.svd(data - mean, full_matrices=False)
        self.mean.copy_(mean)
        self.components.copy_(vh[: self.latent_dim])
        self.singular_values.copy_(singular_values[: self.latent_dim])
        self.fitted.fill_(True)

    def _require_fit(self) -> None:
        if not bool(self.fitted):
            raise RuntimeError("PCAAutoencoder is not fitted: call fit() (or load a checkpoint) first")

    def encode(self, vertices: torch.Tensor, key: str | None = None) -> torch.Tensor:
        self._require_fit()
        flat = vertices.reshape(vertices.shape[0], -1).to(torch.float64)
        return ((flat - self.mean) @ self.components.T).to(vertices.dtype)

    def decode(self, latent: torch.Tensor, key: str | None = None) -> torch.Tensor:
        self._require_fit()
        flat = self.mean + latent.to(torch.float64) @ self.components
        return flat.reshape(latent.shape[0], self.n_vertices, 3).to(latent.dtype)
