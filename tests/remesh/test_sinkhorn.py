"""The numba Sinkhorn divergence (meshae.remesh.sinkhorn) against geomloss and closed forms."""

import numpy as np
import pytest
import torch

from meshae.remesh import sinkhorn as S
from meshae.remesh.losses import SinkhornLoss


def _clouds(n=300, m=200, seed=0):
    rng = np.random.default_rng(seed)
    return rng.random((n, 3)) * 2 - 1, rng.random((m, 3)) * 1.5 - 0.5


def _geomloss(x, y, blur, scaling):
    from geomloss import SamplesLoss

    X = torch.tensor(x, dtype=torch.float64, requires_grad=True)
    value = SamplesLoss("sinkhorn", p=2, blur=blur, scaling=scaling, debias=True, backend="tensorized")(
        X, torch.tensor(y, dtype=torch.float64))
    return float(value.detach()), torch.autograd.grad(value, X)[0].numpy()


@pytest.mark.parametrize("eps", [1.0, 1e-2, 1e-4, 1e-6])
def test_softmin_kernel_equals_a_float64_logsumexp(eps):
    x, y = _clouds()
    h = np.random.default_rng(1).standard_normal(len(y)).astype(np.float32)
    out = np.empty((len(x), 1), np.float32)
    S._reduce_rows(x.astype(np.float32), np.ascontiguousarray(y.T, dtype=np.float32), h, np.float32(eps), out, 2, False)
    out = out[:, 0]
    x32, y32 = x.astype(np.float32).astype(np.float64), y.astype(np.float32).astype(np.float64)
    cost = 0.5 * ((x32[:, None] - y32[None]) ** 2).sum(-1)
    terms = h.astype(np.float64)[None] - cost / eps
    top = terms.max(1)
    reference = -eps * (top + np.log(np.exp(terms - top[:, None]).sum(1)))
    assert np.abs(out - reference).max() <= 1e-6 * max(1.0, np.abs(reference).max())


def test_schedule_is_geomlosss():
    from geomloss._legacy.sinkhorn_divergence import epsilon_schedule

    assert S.epsilon_schedule(3.1, 0.01, 0.5) == pytest.approx(epsilon_schedule(2, 3.1, 0.01, 0.5), rel=1e-12)


@pytest.mark.parametrize("blur, scaling", [(0.01, 0.5), (0.05, 0.9)])
def test_value_equals_geomlosss(blur, scaling):
    x, y = _clouds()
    ours, _ = S.debiased_sinkhorn(x, y, blur=blur, scaling=scaling)
    reference, _ = _geomloss(x, y, blur, scaling)
    assert ours == pytest.approx(reference, rel=1e-5)


def test_gradient_equals_geomlosss_when_converged():
    """At a converged setting the closed-form gradient a_i (T_aa - T_ab) is geomloss's autograd one."""
    x, y = _clouds()
    _, ours = S.debiased_sinkhorn(x, y, blur=0.05, scaling=0.99)
    _, reference = _geomloss(x, y, 0.05, 0.99)
    assert np.linalg.norm(ours - reference) <= 5e-3 * np.linalg.norm(reference)  # 9e-3 at scaling 0.95


def test_fast_schedule_gradient_is_as_close_to_the_converged_one_as_geomlosss():
    """With scaling 0.5 neither is converged; ours is no farther from the converged gradient."""
    x, y = _clouds(600, 600)
    _, converged = _geomloss(x, y, 0.01, 0.99)
    _, ours = S.debiased_sinkhorn(x, y, blur=0.01, scaling=0.5)
    _, theirs = _geomloss(x, y, 0.01, 0.5)
    distance = lambda g: np.linalg.norm(g - converged) / np.linalg.norm(converged)  # noqa: E731
    assert distance(ours) <= 1.05 * distance(theirs)


def test_translation_costs_half_the_squared_shift_and_identity_nothing():
    x, _ = _clouds(400, 1)
    shift = np.array([0.3, 0.1, 0.0])
    value, gradient = S.debiased_sinkhorn(x, x + shift, blur=0.01, scaling=0.5)
    assert value == pytest.approx(0.5 * shift @ shift, rel=3e-3)
    # every point is pulled along the shift, with its mass 1/n
    assert np.allclose(gradient * len(x), -shift, atol=2e-2)
    assert abs(S.debiased_sinkhorn(x, x, blur=0.01, scaling=0.5)[0]) < 1e-6


def test_torch_function_backpropagates_the_gradient_to_x_only():
    x, y = _clouds()
    X = torch.tensor(x, dtype=torch.float32, requires_grad=True)
    value = S.sinkhorn_divergence(X, torch.tensor(y, dtype=torch.float32), 0.01, 0.5)
    (2.0 * value).backward()
    _, gradient = S.debiased_sinkhorn(x, y, blur=0.01, scaling=0.5)
    assert np.allclose(X.grad.numpy(), 2.0 * gradient, rtol=1e-3, atol=1e-6)
    with pytest.raises(ValueError, match="detach y"):
        S.sinkhorn_divergence(X, torch.tensor(y, dtype=torch.float32, requires_grad=True))


def test_sinkhorn_loss_takes_numba_on_cpu_and_agrees_with_geomloss():
    x, y = _clouds()
    X, Y = torch.tensor(x, dtype=torch.float32), torch.tensor(y, dtype=torch.float32)
    auto = SinkhornLoss(blur=0.01, scaling=0.5)
    assert auto._backend_for(X) == "numba"
    reference = SinkhornLoss(blur=0.01, scaling=0.5, backend="tensorized")
    assert float(auto(X, Y)) == pytest.approx(float(reference(X, Y)), rel=1e-4)
    with pytest.raises(ValueError, match="uniform weights"):
        auto(X, Y, torch.ones(len(x)))
    with pytest.raises(ValueError, match="backend"):
        SinkhornLoss(backend="keops")


def test_bad_points_are_refused():
    x, y = _clouds()
    with pytest.raises(ValueError, match=r"\(n, 3\)"):
        S.debiased_sinkhorn(x[:, :2], y)
    x[3, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        S.debiased_sinkhorn(x, y)
