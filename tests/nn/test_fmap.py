"""Differentiable functional maps (meshae.nn.fmap): the exact solve of the regularized map, the
resolvent mask's zeros, the identity as the fixed point between a shape and itself, and the
structure losses."""

from __future__ import annotations

import pytest
import torch

from meshae.nn.fmap import fmap_structure_loss, regularized_fmap, resolvent_mask


def _spectrum(k: int, seed: int = 0) -> torch.Tensor:
    return torch.sort(torch.rand(k, generator=torch.Generator().manual_seed(seed), dtype=torch.float64) * 50).values


def test_resolvent_mask_vanishes_where_the_spectra_agree_and_only_there():
    evals = _spectrum(12)
    mask = resolvent_mask(evals, evals)
    assert mask.shape == (12, 12)
    torch.testing.assert_close(torch.diagonal(mask), torch.zeros(12, dtype=torch.float64))
    off = mask[~torch.eye(12, dtype=torch.bool)]
    assert (off > 0).all()
    assert mask[0, -1] > mask[0, 1]  # farther eigenvalues weigh more


def test_without_regularization_the_map_is_the_least_squares_solution():
    generator = torch.Generator().manual_seed(1)
    a = torch.randn(8, 40, generator=generator, dtype=torch.float64)
    b = torch.randn(6, 40, generator=generator, dtype=torch.float64)
    c = regularized_fmap(a, b, _spectrum(8), _spectrum(6, 1), weight=0.0)
    expected = torch.linalg.lstsq(a.T, b.T).solution.T  # min |C A - B|
    torch.testing.assert_close(c, expected)


def test_regularized_map_between_a_shape_and_itself_is_the_identity_and_the_penalty_acts_off_it():
    generator = torch.Generator().manual_seed(2)
    a = torch.randn(10, 64, generator=generator, dtype=torch.float64)
    evals = _spectrum(10)
    torch.testing.assert_close(regularized_fmap(a, a, evals, evals, weight=100.0), torch.eye(10, dtype=torch.float64))
    b = torch.randn(10, 64, generator=generator, dtype=torch.float64)
    free, pulled = regularized_fmap(a, b, evals, evals, weight=0.0), regularized_fmap(a, b, evals, evals, weight=1e4)
    mask = resolvent_mask(evals, evals)
    heavy = mask > mask.median()
    assert pulled[heavy].abs().mean() < 0.5 * free[heavy].abs().mean()


def test_structure_loss_is_zero_exactly_for_an_orthogonal_pair_and_differentiable():
    q, _ = torch.linalg.qr(torch.randn(7, 7, generator=torch.Generator().manual_seed(3), dtype=torch.float64))
    assert float(fmap_structure_loss(q, q.T)) == pytest.approx(0.0, abs=1e-20)
    c = (1.1 * q).requires_grad_()
    loss = fmap_structure_loss(c, q.T, bijectivity=1.0, orthogonality=0.0)
    loss.backward()
    assert loss.item() > 0 and torch.isfinite(c.grad).all() and c.grad.abs().sum() > 0
    with pytest.raises(ValueError, match="square"):
        fmap_structure_loss(torch.zeros(3, 4), torch.zeros(4, 3))
