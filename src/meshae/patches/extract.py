"""Semi-regular patches as tensors: extraction, centring and reassembly (§5.2, §8.4).

An SR mesh of level ``rl`` is a set of regular triangular patches, one per base face, whose
grid points are listed in the patch table ``patch_vertices (nb, P)`` of
:mod:`meshae.remesh.subdivide` (``P = (2**rl + 1)(2**rl + 2) / 2``, 153 at ``rl = 4``). Vertices
on base edges and corners belong to several patches. CoSMA and the patch PCA work patch by
patch with shared weights: every patch is translated to zero mean (§8.4, the centres are kept
to reassemble), and the full mesh is reassembled by averaging the copies of shared vertices.
Padding and rotations of CoSMA's patches build on these (``meshae.patches`` of the CoSMA issue).
"""

from __future__ import annotations

import torch

__all__ = ["extract_patches", "assemble_patches", "patch_multiplicity", "centre_patches"]


def extract_patches(vertices: torch.Tensor, patch_vertices: torch.Tensor) -> torch.Tensor:
    """``(B, n, d)`` vertex values → ``(B, nb, P, d)`` values at every patch's grid points."""
    return vertices[:, patch_vertices]


def patch_multiplicity(patch_vertices: torch.Tensor, n_vertices: int) -> torch.Tensor:
    """``(n,)`` number of patch grid points that are copies of each vertex (1 inside a patch,
    2 on a base edge, the valence at a base vertex) — the weights of eq. (5.9) are its inverse."""
    counts = torch.zeros(n_vertices, dtype=torch.float64, device=patch_vertices.device)
    counts.index_add_(0, patch_vertices.reshape(-1), torch.ones(patch_vertices.numel(), dtype=torch.float64,
                                                                 device=patch_vertices.device))
    return counts


def assemble_patches(patches: torch.Tensor, patch_vertices: torch.Tensor, n_vertices: int,
                     counts: torch.Tensor | None = None) -> torch.Tensor:
    """``(B, nb, P, d)`` patch values → ``(B, n, d)`` mesh values, shared vertices averaged.

    ``counts`` is :func:`patch_multiplicity` of the table, when the caller keeps it (it depends
    on the connectivity only).

    Raises:
        ValueError: a vertex of the mesh lies in no patch (the table does not cover the mesh).
    """
    batch, _, _, dim = patches.shape
    if counts is None:
        counts = patch_multiplicity(patch_vertices, n_vertices)
    if bool((counts == 0).any()):
        raise ValueError(f"assemble_patches: {int((counts == 0).sum())} of {n_vertices} vertices lie in no patch")
    summed = patches.new_zeros(batch, n_vertices, dim)
    summed.index_add_(1, patch_vertices.reshape(-1), patches.reshape(batch, -1, dim))
    return summed / counts.to(patches.dtype)[None, :, None]


def centre_patches(patches: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Translate every patch ``(B, nb, P, 3)`` to zero mean (§8.4); returns it and the centres ``(B, nb, 1, 3)``."""
    centres = patches.mean(dim=2, keepdim=True)
    return patches - centres, centres
