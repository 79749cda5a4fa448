"""DiffusionNet [SACO22] (meshae.nn.diffusionnet) and its operators (meshae.geometry.diffusion_operators).

Thesis Table 5.2 fixes the parameter counts; the operators are checked against exact answers
(linear functions on a plane, projections in the spectral basis), the network for its rigid
invariance with HKS inputs, batching, the two sparse back ends and a small fit.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch
import trimesh

from meshae.errors import MeshDataError
from meshae.geometry import diffusion_operators as operators_module
from meshae.geometry.descriptors import hks
from meshae.geometry.diffusion_operators import DiffusionOperators, diffusion_operators
from meshae.geometry.laplacian import laplacian
from meshae.geometry.spectral import SpectralBasis, spectral_basis
from meshae.nn.diffusionnet import (
    DiffusionNet,
    LearnedTimeDiffusion,
    MiniMLP,
    SpatialGradientFeatures,
    _divergence,
    _gradient,
    tangent_gradient,
)

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _count(module: torch.nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())


def _blob(subdivisions: int = 3, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """An icosphere stretched and bumped without symmetries (distinct eigenvalues)."""
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
    vertices = np.asarray(sphere.vertices) * (1.0, 0.8, 0.6)
    vertices = vertices + 0.1 * np.sin(3.0 * vertices[:, [1, 2, 0]] + seed)
    return vertices, np.asarray(sphere.faces)


def _plane_grid(size: int = 9, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A jittered triangulated square grid placed in a random plane of R^3; also the plane normal."""
    rng = np.random.default_rng(seed)
    u, v = np.meshgrid(np.arange(size, dtype=float), np.arange(size, dtype=float), indexing="ij")
    uv = np.stack([u.ravel(), v.ravel()], axis=1)
    interior = (uv > 0).all(axis=1) & (uv < size - 1).all(axis=1)
    uv[interior] += rng.uniform(-0.3, 0.3, size=(interior.sum(), 2))
    index = np.arange(size * size).reshape(size, size)
    a, b, c, d = index[:-1, :-1].ravel(), index[1:, :-1].ravel(), index[:-1, 1:].ravel(), index[1:, 1:].ravel()
    faces = np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, c], 1)])
    rotation = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    vertices = np.concatenate([uv, np.zeros((len(uv), 1))], axis=1) @ rotation.T + rng.normal(size=3)
    return vertices, faces, rotation[:, 2]


# ----------------------------------------------------------------------------- parameter counts


@pytest.mark.parametrize("features,total", [(40, 933_291), (22, 928_665), (3, 923_782)])
def test_parameter_counts_match_table_5_2(features, total):
    encoder, decoder = DiffusionNet(3, features), DiffusionNet(features + 3, 3)
    if features == 40:
        assert (_count(encoder), _count(decoder)) == (466_472, 466_819)
    assert _count(encoder) + _count(decoder) == total


def test_block_structure_and_options():
    net = DiffusionNet(3, 5, C_width=8, N_block=2, mlp_hidden_dims=[16], with_gradient_rotations=False)
    block = net.blocks[0]
    assert block.gradient_features.A_im is None
    assert [m.in_features for m in block.mlp if isinstance(m, torch.nn.Linear)] == [24, 16]
    plain = DiffusionNet(3, 5, C_width=8, N_block=1, with_gradient_features=False)
    assert plain.blocks[0].gradient_features is None
    assert plain.blocks[0].mlp[0].in_features == 16
    mlp = MiniMLP([4, 6, 2], dropout=True)
    assert [type(m).__name__ for m in mlp] == ["Linear", "ReLU", "UniformDropout", "Linear"]
    assert mlp[2].p == 0.5
    with pytest.raises(ValueError, match="dropout"):
        MiniMLP([4, 2], dropout=1.5)


def test_uniform_dropout_drops_a_fraction_p_keeps_the_mean_and_is_the_identity_in_evaluation():
    from meshae.nn.diffusionnet import UniformDropout

    torch.manual_seed(0)
    dropout = UniformDropout(0.3).train()
    x = torch.ones(400, 500, requires_grad=True)
    y = dropout(x)
    kept = y != 0
    assert abs(kept.float().mean().item() - 0.7) < 0.005  # 200,000 draws: std 0.001
    assert torch.allclose(y[kept], torch.full_like(y[kept], 1 / 0.7))
    assert abs(y.mean().item() - 1.0) < 0.01
    y.sum().backward()
    assert torch.equal(x.grad, y.detach())  # d(x * mask)/dx = mask
    assert dropout.eval()(x) is x


# ----------------------------------------------------------------------------- operators


def test_gradient_is_exact_for_linear_functions_on_a_plane():
    vertices, faces, normal = _plane_grid()
    ops = diffusion_operators(vertices, faces, k=8, cache=False)
    frames = ops.frames
    assert np.allclose(np.abs(frames[:, 2] @ normal), 1.0)
    assert np.allclose(np.einsum("nij,nkj->nik", frames, frames), np.eye(3), atol=1e-12)  # orthonormal
    assert np.allclose(np.linalg.det(frames), 1.0)  # right-handed
    direction = np.array([0.3, -1.2, 0.7])
    f = vertices @ direction + 2.0
    gradient = np.stack([ops.grad_x @ f, ops.grad_y @ f], axis=1)
    expected = np.stack([frames[:, 0] @ direction, frames[:, 1] @ direction], axis=1)  # tangent part, in frame
    np.testing.assert_allclose(gradient, expected, rtol=1e-5, atol=1e-5 * np.abs(expected).max())
    assert np.abs(ops.grad_x @ np.ones(len(f))).max() < 1e-9  # constants have no gradient


def test_gradient_on_a_sphere_is_the_tangent_projection():
    sphere = trimesh.creation.icosphere(subdivisions=3)
    vertices, faces = np.asarray(sphere.vertices), np.asarray(sphere.faces)
    ops = diffusion_operators(vertices, faces, k=8, cache=False)
    normals = ops.frames[:, 2]
    assert np.min(np.sum(normals * vertices, axis=1)) > 0.999  # outward, radial
    f = vertices[:, 2]
    gradient = (ops.grad_x @ f)[:, None] * ops.frames[:, 0] + (ops.grad_y @ f)[:, None] * ops.frames[:, 1]
    assert np.abs(np.sum(gradient * normals, axis=1)).max() < 1e-12  # tangent
    expected = np.array([0.0, 0.0, 1.0]) - normals[:, 2:3] * normals  # e_z minus its normal part
    error = np.linalg.norm(gradient - expected, axis=1).max()
    assert error < 0.05  # first-order accurate on 642 vertices


def test_operators_come_from_the_robust_spectral_basis():
    vertices, faces = _blob()
    ops = diffusion_operators(vertices, faces, k=16, cache=False)
    basis = spectral_basis(vertices, faces, 16, kind="robust", cache=False)
    np.testing.assert_allclose(ops.evals, basis.evals)
    np.testing.assert_allclose(ops.mass, basis.mass)
    gram = ops.evecs.T @ (ops.mass[:, None] * ops.evecs)
    np.testing.assert_allclose(gram, np.eye(16), atol=1e-8)
    assert ops.grad_x.shape == ops.grad_y.shape == (len(vertices), len(vertices))
    assert (ops.n_vertices, ops.k) == (len(vertices), 16)


def test_operators_reject_bad_input():
    vertices, faces = _blob(1)
    with pytest.raises(MeshDataError, match="out of range"):
        diffusion_operators(vertices, faces + len(vertices), k=4, cache=False)
    broken = vertices.copy()
    broken[3] = np.nan
    with pytest.raises(MeshDataError, match="NaN"):
        diffusion_operators(broken, faces, k=4, cache=False)
    with pytest.raises(ValueError, match="k must be"):
        diffusion_operators(vertices, faces, k=len(vertices) + 1, cache=False)
    with pytest.raises(ValueError, match="regularization"):
        diffusion_operators(vertices, faces, k=4, cache=False, regularization=-1.0)


def test_gradient_operators_are_cached_on_disk(monkeypatch):
    vertices, faces = _blob(2, seed=17)  # a mesh no other test uses: the first call must compute
    calls = []
    compute = operators_module._gradient_arrays
    monkeypatch.setattr(operators_module, "_gradient_arrays", lambda *a: calls.append(1) or compute(*a))
    first = diffusion_operators(vertices, faces, k=8)
    second = diffusion_operators(vertices, faces, k=8)
    assert len(calls) == 1
    for name in ("grad_x", "grad_y"):
        a, b = getattr(first, name), getattr(second, name)
        assert (a != b).nnz == 0 and np.array_equal(a.indptr, b.indptr)
    np.testing.assert_array_equal(first.frames, second.frames)
    diffusion_operators(vertices, faces, k=8, cache=False)
    diffusion_operators(vertices, faces, k=8, regularization=1e-4)  # another key
    assert len(calls) == 3


# ----------------------------------------------------------------------------- layers


@pytest.fixture(scope="module")
def blob_ops() -> tuple[np.ndarray, np.ndarray, DiffusionOperators]:
    vertices, faces = _blob()
    return vertices, faces, diffusion_operators(vertices, faces, k=32)


def test_diffusion_at_time_zero_projects_and_later_times_smooth(blob_ops):
    vertices, faces, ops = blob_ops
    torch_ops = ops.to_torch(dtype=torch.float64)
    diffusion = LearnedTimeDiffusion(3).double()
    rng = np.random.default_rng(0)
    in_span = ops.evecs @ rng.normal(size=(ops.k, 3))
    x = torch.as_tensor(in_span)[:, None, :]
    np.testing.assert_allclose(diffusion(x, torch_ops)[:, 0].detach().numpy(), in_span, atol=1e-10)
    noise = rng.normal(size=(len(vertices), 1))
    projection = ops.evecs @ (ops.evecs.T @ (ops.mass[:, None] * noise))
    stiffness, _ = laplacian(vertices, faces, kind="robust")
    energies = []
    for time in (0.0, 1e-3, 1e-2, 1e-1):
        with torch.no_grad():
            diffusion.diffusion_time.fill_(time)
        out = diffusion(torch.as_tensor(noise).expand(-1, 3)[:, None, :], torch_ops)[:, 0, 0].detach().numpy()
        if time == 0.0:
            np.testing.assert_allclose(out, projection[:, 0], atol=1e-10)
        energies.append(float(out @ (stiffness @ out)))
    assert all(a > b for a, b in zip(energies, energies[1:]))
    assert energies[-1] < 0.5 * energies[0]


def test_negative_times_are_projected_to_zero(blob_ops):
    _, _, ops = blob_ops
    diffusion = LearnedTimeDiffusion(4)
    with torch.no_grad():
        diffusion.diffusion_time.copy_(torch.tensor([-1.0, 0.0, 0.5, -0.1]))
    diffusion(torch.zeros(ops.n_vertices, 1, 4), ops.to_torch())
    assert diffusion.diffusion_time.tolist() == [0.0, 0.0, 0.5, 0.0]


def test_gradient_kernel_matches_torch_sparse_and_its_adjoint(blob_ops):
    _, _, ops = blob_ops
    torch_ops = ops.to_torch(dtype=torch.float64)
    torch.manual_seed(0)
    x = torch.randn(ops.n_vertices, 2, 3, dtype=torch.float64)
    g = torch.randn(ops.n_vertices, 2, 2, 3, dtype=torch.float64)
    forward = _gradient(x, torch_ops, use_kernel=True)
    torch.testing.assert_close(forward, _gradient(x, torch_ops, use_kernel=False))
    torch.testing.assert_close(forward[:, 1, 0, 2].numpy(), ops.grad_x @ x[:, 1, 2].numpy())
    torch.testing.assert_close(forward[:, 0, 1, 1].numpy(), ops.grad_y @ x[:, 0, 1].numpy())
    adjoint = _divergence(g, torch_ops, use_kernel=True)
    torch.testing.assert_close(adjoint, _divergence(g, torch_ops, use_kernel=False))
    torch.testing.assert_close((forward * g).sum(), (x * adjoint).sum())  # <G x, g> = <x, G^T g>
    small = x[:, :1, :1].clone().requires_grad_()
    assert torch.autograd.gradcheck(lambda t: tangent_gradient(t, torch_ops), (small,))


def test_gradient_kernel_row_blocks_in_threads_agree(blob_ops, monkeypatch):
    from meshae.nn import diffusionnet

    _, _, ops = blob_ops
    torch_ops = ops.to_torch()
    x = torch.randn(ops.n_vertices, 1, 8)
    g = torch.randn(ops.n_vertices, 1, 2, 8)
    single = _gradient(x, torch_ops), _divergence(g, torch_ops)
    monkeypatch.setattr(diffusionnet, "MIN_ROWS_PER_THREAD", 50)
    threads = torch.get_num_threads()
    torch.set_num_threads(3)
    try:
        blocks = _gradient(x, torch_ops), _divergence(g, torch_ops)
    finally:
        torch.set_num_threads(threads)
    for a, b in zip(single, blocks):
        assert torch.equal(a, b)


def test_gradient_features_do_not_depend_on_the_tangent_frames(blob_ops):
    """Rotating every frame by its own angle turns g into e^{-i theta} g: Re <g, A g> is unchanged."""
    _, _, ops = blob_ops
    torch_ops = ops.to_torch(dtype=torch.float64)
    theta = np.random.default_rng(1).uniform(0, 2 * np.pi, ops.n_vertices)
    cos, sin = np.cos(theta)[:, None], np.sin(theta)[:, None]
    rotated = DiffusionOperators(
        ops.mass, ops.evals, ops.evecs,
        ops.grad_x.multiply(cos).tocsr() + ops.grad_y.multiply(sin).tocsr(),
        ops.grad_y.multiply(cos).tocsr() - ops.grad_x.multiply(sin).tocsr(),
        ops.frames,
    ).to_torch(dtype=torch.float64)
    layer = SpatialGradientFeatures(5).double()
    x = torch.randn(ops.n_vertices, 2, 5, dtype=torch.float64)
    torch.testing.assert_close(layer(x, torch_ops), layer(x, rotated))


def test_hand_written_backward_passes_pass_gradcheck():
    from meshae.nn.diffusionnet import _RotatedInnerProduct

    torch.manual_seed(0)
    g = torch.randn(7, 6, dtype=torch.float64, requires_grad=True)
    mixing = torch.randn(6, 6, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(_RotatedInnerProduct.apply, (g, mixing))
    vertices, faces = _blob(1)
    ops = diffusion_operators(vertices, faces, k=10, cache=False).to_torch(dtype=torch.float64)
    net = DiffusionNet(2, 2, C_width=4, N_block=2).double()
    with torch.no_grad():
        for block in net.blocks:
            block.diffusion.diffusion_time.uniform_(0.01, 0.1)
    x = torch.randn(2, ops.n_vertices, 2, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(lambda t: net(t, ops), (x,))


# ----------------------------------------------------------------------------- network


def _rigid(vertices: np.ndarray, seed: int = 3) -> np.ndarray:
    rng = np.random.default_rng(seed)
    rotation = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    rotation *= np.sign(np.linalg.det(rotation))
    return vertices @ rotation.T + rng.normal(size=3)


def test_hks_network_is_invariant_to_rigid_motions(blob_ops):
    vertices, faces, ops = blob_ops
    moved = diffusion_operators(_rigid(vertices), faces, k=32)
    torch.manual_seed(0)
    net = DiffusionNet(16, 4, C_width=32, N_block=2).eval()
    with torch.no_grad():
        for block in net.blocks:
            block.diffusion.diffusion_time.uniform_(0.0, 0.05)
    outputs = []
    for operators in (ops, moved):
        basis = SpectralBasis(operators.evals, operators.evecs, operators.mass)
        features = torch.as_tensor(hks(basis, n_times=16), dtype=torch.float32)
        with torch.no_grad():
            outputs.append(net(features, operators.to_torch()))
    scale = outputs[0].abs().max()
    assert float((outputs[0] - outputs[1]).abs().max() / scale) < 1e-4


def test_batched_frames_match_single_frames(blob_ops):
    vertices, _, ops = blob_ops
    torch_ops = ops.to_torch()
    torch.manual_seed(0)
    net = DiffusionNet(3, 2, C_width=16, N_block=2)
    with torch.no_grad():  # non-zero times so that the diffusion matters
        for block in net.blocks:
            block.diffusion.diffusion_time.uniform_(0.0, 0.05)
    frames = torch.as_tensor(np.stack([vertices, 1.1 * vertices, vertices[:, ::-1].copy()]), dtype=torch.float32)
    batched = net(frames, torch_ops)
    assert batched.shape == (3, len(vertices), 2)
    for index in range(3):
        torch.testing.assert_close(batched[index], net(frames[index], torch_ops), rtol=1e-4, atol=1e-5)


def test_network_rejects_mismatched_input(blob_ops):
    _, _, ops = blob_ops
    net = DiffusionNet(3, 2, C_width=8, N_block=1)
    with pytest.raises(ValueError, match="shape"):
        net(torch.zeros(ops.n_vertices + 1, 3), ops.to_torch())
    with pytest.raises(ValueError, match="shape"):
        net(torch.zeros(ops.n_vertices, 4), ops.to_torch())
    with pytest.raises(ValueError, match="float64"):
        net(torch.zeros(ops.n_vertices, 3, dtype=torch.float64), ops.to_torch())
    with pytest.raises(TypeError, match="to_torch"):
        net(torch.zeros(ops.n_vertices, 3), ops)


def test_small_network_fits_a_smooth_target(blob_ops):
    vertices, _, ops = blob_ops
    torch_ops = ops.to_torch()
    x = torch.as_tensor(vertices, dtype=torch.float32)
    target = torch.stack([torch.sin(2 * x[:, 0]), x[:, 1] * x[:, 2], torch.cos(3 * x[:, 2])], dim=1)
    torch.manual_seed(0)
    net = DiffusionNet(3, 3, C_width=32, N_block=2, dropout=0.0)
    optimizer = torch.optim.Adam(net.parameters(), lr=3e-3)
    losses = []
    for _ in range(100):
        optimizer.zero_grad()
        loss = torch.nn.functional.mse_loss(net(x, torch_ops), target)
        loss.backward()
        optimizer.step()
        losses.append(loss.item())
    assert losses[-1] < losses[0] / 10
    assert all(block.diffusion.diffusion_time.min() >= 0 for block in net.blocks)
