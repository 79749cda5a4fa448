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


def _assert_equals_the_cdist_form(target, reconstruction, use_kernel):
    ours = pairwise_distance_loss(target, reconstruction, use_kernel=use_kernel)
    ours_grads = torch.autograd.grad(ours, (target, reconstruction))
    reference = _reference(target, reconstruction)
    reference_grads = torch.autograd.grad(reference, (target, reconstruction))
    torch.testing.assert_close(ours, reference, rtol=1e-10, atol=1e-14)
    for mine, theirs in zip(ours_grads, reference_grads):
        torch.testing.assert_close(mine, theirs, rtol=1e-8, atol=1e-12)


def test_blockwise_loss_and_gradients_equal_the_cdist_form(monkeypatch):
    monkeypatch.setattr(losses, "BLOCK_ELEMENTS", 7 * 40)  # 6 blocks of 7 rows and one of 5
    assert len(losses._blocks(40)) == 6
    target, reconstruction = _pair()
    _assert_equals_the_cdist_form(target, reconstruction, use_kernel=False)


def test_blockwise_loss_passes_gradcheck(monkeypatch):
    monkeypatch.setattr(losses, "BLOCK_ELEMENTS", 3 * 12)
    target, reconstruction = _pair(seed=1, batch=2, n=12)
    assert torch.autograd.gradcheck(lambda t, r: pairwise_distance_loss(t, r, use_kernel=False), (target, reconstruction))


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


def test_pair_kernel_loss_and_gradients_equal_the_cdist_form():
    target, reconstruction = _pair(seed=3, n=200)
    reconstruction.data[:, 7] = reconstruction.data[:, 3]  # a pair at distance 0 in the reconstruction
    _assert_equals_the_cdist_form(target, reconstruction, use_kernel=True)


def test_pair_kernel_passes_gradcheck_and_is_the_default_on_a_cpu():
    target, reconstruction = _pair(seed=4, batch=2, n=12)
    assert torch.autograd.gradcheck(lambda t, r: pairwise_distance_loss(t, r, use_kernel=True), (target, reconstruction))
    loss = pairwise_distance_loss(target, reconstruction)
    assert loss.grad_fn.__class__.__name__ == "_PairKernelLossBackward"
    planar = pairwise_distance_loss(target[..., :2], reconstruction[..., :2])  # d = 2: the block form
    assert planar.grad_fn.__class__.__name__ == "_PairwiseDistanceLossBackward"
    with pytest.raises(ValueError, match="d = 3"):
        pairwise_distance_loss(target[..., :2], reconstruction[..., :2], use_kernel=True)


def test_pair_kernel_in_float32_matches_and_its_threads_agree(monkeypatch):
    target, reconstruction = (x.detach().float() for x in _pair(seed=5, n=3000))
    reconstruction.requires_grad_()
    default = pairwise_distance_loss(target, reconstruction, use_kernel=True)
    (default_grad,) = torch.autograd.grad(default, reconstruction)
    reference = _reference(target.double(), reconstruction.double())
    torch.testing.assert_close(default.double(), reference, rtol=1e-6, atol=0)
    monkeypatch.setattr(losses, "MIN_KERNEL_ROWS", 100)
    threads = torch.get_num_threads()
    torch.set_num_threads(3)
    try:
        blocks = pairwise_distance_loss(target, reconstruction, use_kernel=True)
        (blocks_grad,) = torch.autograd.grad(blocks, reconstruction)
    finally:
        torch.set_num_threads(threads)
    assert torch.equal(default, blocks) and torch.equal(default_grad, blocks_grad)  # rows are independent
