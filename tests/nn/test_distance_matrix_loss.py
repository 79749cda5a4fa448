import pytest
import torch

from meshae.nn import losses
from meshae.nn.losses import distance_matrix_loss, pairwise_distance_loss


def _reference(target, reconstruction):
    return torch.mean((torch.cdist(target, target) - torch.cdist(reconstruction, reconstruction)) ** 2)


def _pair(seed=0, batch=2, n=40):
    generator = torch.Generator().manual_seed(seed)
    target = torch.randn(batch, n, 3, dtype=torch.float64, generator=generator)
    reconstruction = target + 0.1 * torch.randn(batch, n, 3, dtype=torch.float64, generator=generator) + 2.0
    return target.requires_grad_(), reconstruction.requires_grad_()


def test_blockwise_loss_and_gradients_equal_the_cdist_form(monkeypatch):
    monkeypatch.setattr(losses, "BLOCK_ELEMENTS", 7 * 40)  # 6 blocks of 7 rows and one of 5
    assert len(losses._blocks(40)) == 6
    target, reconstruction = _pair()
    ours = pairwise_distance_loss(target, reconstruction)
    ours_grads = torch.autograd.grad(ours, (target, reconstruction))
    reference = _reference(target, reconstruction)
    reference_grads = torch.autograd.grad(reference, (target, reconstruction))
    torch.testing.assert_close(ours, reference, rtol=1e-10, atol=1e-14)
    for mine, theirs in zip(ours_grads, reference_grads):
        torch.testing.assert_close(mine, theirs, rtol=1e-8, atol=1e-12)


def test_blockwise_loss_passes_gradcheck(monkeypatch):
    monkeypatch.setattr(losses, "BLOCK_ELEMENTS", 3 * 12)
    target, reconstruction = _pair(seed=1, batch=2, n=12)
    assert torch.autograd.gradcheck(pairwise_distance_loss, (target, reconstruction))


def test_float32_loss_matches_and_resampling_draws_the_same_vertices():
    target, reconstruction = (x.detach().float() for x in _pair(seed=2, n=300))
    torch.testing.assert_close(pairwise_distance_loss(target, reconstruction), _reference(target, reconstruction),
                               rtol=1e-4, atol=0)
    torch.manual_seed(5)
    ours = distance_matrix_loss(target, reconstruction, max_vertices=100)
    torch.manual_seed(5)
    chosen = torch.randperm(300)[:100]
    torch.testing.assert_close(ours, _reference(target[:, chosen], reconstruction[:, chosen]), rtol=1e-4, atol=0)


def test_mismatched_shapes_are_rejected():
    target, reconstruction = _pair()
    with pytest.raises(ValueError, match=r"\(B, n, d\)"):
        pairwise_distance_loss(target, reconstruction[:, :-1])
