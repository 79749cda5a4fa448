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
from torch import nn

from meshae.models.base import MeshAutoencoder, register_model

__all__ = ["PCAAutoencoder", "PrincipalBasis"]


class PrincipalBasis(nn.Module):
    """The mean and leading ``k`` principal directions of row vectors ``(N, d)`` (float64 buffers),
    fitted by an SVD of the centred rows; ``project`` and ``expand`` are the linear encoder and
    decoder ``h = W^T (x - mu)``, ``x = mu + W h`` on any leading dimensions."""

    def __init__(self, dim: int, k: int):
        super().__init__()
        self.register_buffer("mean", torch.zeros(dim, dtype=torch.float64))
        self.register_buffer("components", torch.zeros(k, dim, dtype=torch.float64))
        self.register_buffer("singular_values", torch.zeros(k, dtype=torch.float64))
        self.register_buffer("fitted", torch.zeros((), dtype=torch.bool))

    def fit(self, rows: torch.Tensor, what: str) -> None:
        """Fit on ``rows (N, d)``; ``what`` names ``k`` in the error message when ``k`` exceeds the rank."""
        k = self.components.shape[0]
        rows = rows.to(torch.float64)
        if k > min(rows.shape):
            raise ValueError(f"{what} = {k} exceeds the {min(rows.shape)} components that {rows.shape[0]} rows "
                             f"of dimension {rows.shape[1]} allow; lower model.latent_dim")
        mean = rows.mean(dim=0)
        _, singular_values, vh = torch.linalg.svd(rows - mean, full_matrices=False)
        self.mean.copy_(mean)
        self.components.copy_(vh[:k])
        self.singular_values.copy_(singular_values[:k])
        self.fitted.fill_(True)

    def _require_fit(self, owner: str) -> None:
        if not bool(self.fitted):
            raise RuntimeError(f"{owner} is not fitted: call fit() (or load a checkpoint) first")

    def project(self, flat: torch.Tensor) -> torch.Tensor:
        return ((flat.to(torch.float64) - self.mean) @ self.components.T).to(flat.dtype)

    def expand(self, codes: torch.Tensor) -> torch.Tensor:
        return (self.mean + codes.to(torch.float64) @ self.components).to(codes.dtype)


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
        self.basis = PrincipalBasis(3 * self.n_vertices, self.latent_dim)

    @property
    def components(self) -> torch.Tensor:
        return self.basis.components

    def fit(self, train) -> None:
        """Mean and leading ``hr`` right singular vectors of the centred training frames."""
        train_vertices = self.single(train)
        self.check_input(train_vertices)
        self.basis.fit(train_vertices.reshape(train_vertices.shape[0], -1), "PCA latent_dim (hr)")

    def encode(self, vertices: torch.Tensor, key: str | None = None) -> torch.Tensor:
        self.basis._require_fit(type(self).__name__)
        return self.basis.project(vertices.reshape(vertices.shape[0], -1))

    def decode(self, latent: torch.Tensor, key: str | None = None) -> torch.Tensor:
        self.basis._require_fit(type(self).__name__)
        return self.basis.expand(latent).reshape(latent.shape[0], self.n_vertices, 3)
