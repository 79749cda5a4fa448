"""CoSMA's layers (meshae.nn): hexagonal and Chebyshev convolutions on patch grids, pooling maps."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from meshae.nn import CHEB_BACKENDS, HEX_BACKENDS, ChebConv, HexConv, PatchPool, PatchUnpool, hexagdly_taps
from meshae.nn.patch_ops import NodeMap
from meshae.patches import patch_grid, patch_hierarchy


pytestmark = pytest.mark.usefixtures("one_torch_thread")


@pytest.mark.parametrize("kernel_size", [1, 2, 3])
def test_hexagdly_layout_is_a_lattice_translation_and_its_taps_are_the_ks_ring(kernel_size):
    taps = hexagdly_taps(kernel_size)  # asserts even and odd columns agree
    assert len(taps) == 1 + 3 * kernel_size * (kernel_size + 1)  # 7, 19, 37 weights per channel pair


@pytest.mark.parametrize("level,padding,kernel_size", [(4, 2, 2), (4, 2, 1), (3, 1, 1)])
def test_hex_conv_backends_agree_and_count_table_5_1_parameters(level, padding, kernel_size):
    grid = patch_grid(level, padding)
    torch.manual_seed(0)
    layers = {b: HexConv(16, 8, kernel_size, grid, backend=b) for b in HEX_BACKENDS}
    state = layers["hexagdly"].state_dict()
    for layer in layers.values():
        layer.load_state_dict(state)
    x = torch.randn(3, 16, grid.n_nodes)
    reference = layers["hexagdly"](x)
    for backend, layer in layers.items():
        torch.testing.assert_close(layer(x), reference, rtol=1e-5, atol=1e-5, msg=backend)
    assert sum(p.numel() for p in HexConv(3, 16, 2, grid).parameters()) == 912  # 3 x 16 x 19, no bias
    assert sum(p.numel() for p in HexConv(16, 32, 1, grid).parameters()) == 3584


@pytest.mark.parametrize("backend", HEX_BACKENDS)
def test_hex_conv_sees_the_ks_ring_within_the_node_set(backend):
    grid = patch_grid(4, 2)
    layer = HexConv(1, 1, 2, grid, backend=backend)
    with torch.no_grad():
        for name, p in layer.named_parameters():
            p.fill_(1.0)
    for ij in [(5, 5), (-2, 3), (20, -2)]:  # interior, rim, a corner of the full triangle
        x = torch.zeros(1, 1, grid.n_nodes)
        x[0, 0, grid.node_of(*ij)] = 1.0
        hit = torch.nonzero(layer(x)[0, 0]).flatten().numpy()
        d = grid.coords - np.array(ij)
        ring = np.flatnonzero(np.maximum.reduce([abs(d[:, 0]), abs(d[:, 1]), abs(d.sum(1))]) <= 2)
        np.testing.assert_array_equal(np.sort(hit), ring)


@pytest.mark.parametrize("c_in,c_out", [(3, 16), (32, 16), (16, 3)])
def test_cheb_conv_equals_torch_geometric_chebconv(c_in, c_out):
    from torch_geometric.nn import ChebConv as PygChebConv

    grid = patch_grid(4, 2)
    torch.manual_seed(0)
    reference = PygChebConv(c_in, c_out, 6)
    torch.nn.init.normal_(reference.bias)
    assert sum(p.numel() for p in reference.parameters()) == 6 * c_in * c_out + c_out
    batch = 3
    x = torch.randn(batch, c_in, grid.n_nodes)
    edges = torch.as_tensor(np.concatenate([grid.edges, grid.edges[:, ::-1]]).T.copy())
    graph = edges.repeat(1, batch) + torch.arange(batch).repeat_interleave(edges.shape[1]) * grid.n_nodes
    expected = reference(x.transpose(1, 2).reshape(-1, c_in), graph).reshape(batch, grid.n_nodes, c_out).transpose(1, 2)
    for backend in CHEB_BACKENDS:
        layer = ChebConv(c_in, c_out, 6, grid, backend=backend)
        layer.load_state_dict(reference.state_dict())
        out = layer(x.requires_grad_())
        torch.testing.assert_close(out, expected, rtol=1e-5, atol=1e-5, msg=backend)
        out.square().sum().backward()
        assert torch.isfinite(x.grad).all() and all(torch.isfinite(p.grad).all() for p in layer.parameters())
        x.grad = None


def test_cheb_conv_of_order_k_reaches_k_minus_1_rings():
    grid = patch_grid(4, 2)
    layer = ChebConv(1, 1, 4, grid, bias=False)
    x = torch.zeros(1, 1, grid.n_nodes)
    x[0, 0, grid.node_of(8, 4)] = 1.0
    with torch.no_grad():
        support = torch.nonzero(layer(x)[0, 0].abs() > 1e-9).flatten().numpy()
    d = grid.coords[support] - np.array([8, 4])
    assert np.maximum.reduce([abs(d[:, 0]), abs(d[:, 1]), abs(d.sum(1))]).max() == 3


def test_pool_and_unpool_modules_apply_the_hierarchy_maps():
    hierarchy = patch_hierarchy(4, 2, 2)
    x = torch.randn(2, 5, 276, dtype=torch.float64)
    for level in range(2):
        for module, linear_map in ((PatchPool(hierarchy, level), hierarchy.pooling[level]),
                                   (PatchUnpool(hierarchy, level), hierarchy.unpooling[level])):
            source = x if module.n_in == 276 else torch.randn(2, 5, module.n_in, dtype=torch.float64)
            expected = torch.as_tensor(linear_map(source.numpy()))
            torch.testing.assert_close(module(source), expected)
            taps = NodeMap(linear_map, mode="taps")
            torch.testing.assert_close(taps(source), expected)
    assert [PatchPool(hierarchy, 0)(x).shape[-1], PatchPool(hierarchy, 1)(PatchPool(hierarchy, 0)(x)).shape[-1]] == [78, 15]
