"""Hexagonal convolution on a patch grid (§5.2.1, eq. 5.1), built on hexagdly.

A filter of kernel size ``KS`` covers the ``KS``-ring of a vertex: ``1 + Σ_{k=1}^{KS} 6k`` weights
per input/output channel pair (7 for ``KS = 1``, 19 for ``KS = 2``). The thesis uses the hexagdly
implementation [SH19] (``hexagdly==2.0.2``), whose inputs are rectangular arrays with odd columns
shifted half a cell down; :meth:`meshae.patches.grid.PatchGrid.hex_array` places the triangular
patch lattice in such an array so that hexagdly's neighbourhoods are exactly the lattice
neighbourhoods (checked by probing, :func:`hexagdly_taps`). So hexagdly fits, and its kernels are
the parameters of :class:`HexConv` (state dicts and parameter counts are those of
``hexagdly.Conv2d``: Table 5.1's 912 = 3·16·19 for ``KS = 2`` without bias).

:class:`HexConv` is *masked*: the nodes are scattered into a zero array, hexagdly convolves, and
the output is read back at the nodes only — the cells of the array outside the node set stay
zero at every layer. (The authors' spatial code, ``Fraunhofer-SCAI/conv_sr_mesh_autoencoder``,
convolves the whole array and lets the empty cells fill up with responses; masking keeps the
model a function of the padded patch only, as the spectral CoSMA is.)

Three backends compute the same function with the same weights (tested):

* ``"hexagdly"`` — scatter into hexagdly's offset-column array, ``hexagdly.Conv2d`` (one
  ``conv2d`` per sub-kernel and column parity), gather;
* ``"axial"`` — scatter into the *axial* array (cell ``(i, j)``, no column shift), where every
  lattice neighbourhood has the same shape: the hexagonal filter is a ``(2 KS + 1)²`` square
  kernel whose two opposite corner triangles are zero, so one ``torch.nn.functional.conv2d``
  does the whole layer;
* ``"gather"`` — the filter as ``T = 1 + 3 KS (KS + 1)`` taps on the node set: one gather of the
  input and one channel mixing per tap (no array).

The tap of every hexagdly kernel entry is found once by probing hexagdly with one-hot kernels
on a delta input (:func:`hexagdly_taps`), which also verifies that the offset-column layout is a
lattice translation in even and odd columns alike; the other two backends read the weights
through it.

``benchmarks/bench_cosma.py`` times both; see :data:`DEFAULT_HEX_BACKEND`.
"""

from __future__ import annotations

from functools import lru_cache

import hexagdly
import numpy as np
import torch
from torch import nn

from meshae.patches.grid import PatchGrid

__all__ = ["HexConv", "hexagdly_taps", "DEFAULT_HEX_BACKEND", "HEX_BACKENDS"]

HEX_BACKENDS = ("axial", "hexagdly", "gather")
DEFAULT_HEX_BACKEND = "axial"
"""The fastest backend on 2 CPU threads in ``benchmarks/bench_cosma.py`` (all give the same outputs)."""


def _array_to_lattice(rows: np.ndarray, cols: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lattice coordinates (up to a translation) of hexagdly array cells: the inverse of
    ``col = j + c``, ``row = R0 - i - (col + 1) // 2``."""
    return -rows - (cols + 1) // 2, cols


@lru_cache(maxsize=None)
def hexagdly_taps(kernel_size: int) -> tuple[tuple[int, int, int, int, int], ...]:
    """``(kernel, h, w, di, dj)`` for every entry of hexagdly's sub-kernels ``kernel0..kernelKS``:
    the entry multiplies the input at lattice offset ``(-di, -dj)`` of the output node, i.e. an
    input delta at ``X`` answers at ``X + (di, dj)``.

    Raises:
        AssertionError: the probe in an even and an odd column disagree (the array layout would
            not be a lattice translation) or the taps do not cover the ``KS``-ring exactly.
    """
    size = 4 * kernel_size + 5
    conv = hexagdly.Conv2d(1, 1, kernel_size, 1, bias=False)
    kernels = [getattr(conv, f"kernel{t}") for t in range(kernel_size + 1)]
    taps = []
    with torch.no_grad():
        for t, kernel in enumerate(kernels):
            for h in range(kernel.shape[2]):
                for w in range(kernel.shape[3]):
                    for other in kernels:
                        other.zero_()
                    kernel[0, 0, h, w] = 1.0
                    offsets = []
                    for col in (size // 2 - 1, size // 2):  # an odd and an even column
                        image = torch.zeros(1, 1, size, size)
                        row = size // 2
                        image[0, 0, row, col] = 1.0
                        out = conv(image)[0, 0]
                        hit = torch.nonzero(out).numpy()
                        assert len(hit) == 1, f"hexagdly probe: kernel{t}[{h}, {w}] hit {len(hit)} cells"
                        i_out, j_out = _array_to_lattice(hit[0, 0], hit[0, 1])
                        i_in, j_in = _array_to_lattice(np.int64(row), np.int64(col))
                        offsets.append((int(i_out - i_in), int(j_out - j_in)))
                    assert offsets[0] == offsets[1], f"hexagdly kernel{t}[{h}, {w}]: odd/even columns differ {offsets}"
                    taps.append((t, h, w, *offsets[0]))
    offsets = {(di, dj) for *_, di, dj in taps}
    ring = {(di, dj) for di in range(-kernel_size, kernel_size + 1) for dj in range(-kernel_size, kernel_size + 1)
            if max(abs(di), abs(dj), abs(di + dj)) <= kernel_size}
    assert offsets == ring and len(taps) == len(ring), "hexagdly taps are not the KS-ring"
    return tuple(taps)


class HexConv(nn.Module):
    """Masked hexagonal convolution ``(B, C_in, n) → (B, C_out, n)`` on the nodes of ``grid``.

    Args:
        in_channels, out_channels: channels.
        kernel_size: ``KS``, the ring the filter covers.
        grid: the node set (one level of :func:`meshae.patches.grid.patch_hierarchy`).
        bias: add a bias per output channel (Table 5.1's counts: none).
        backend: one of :data:`HEX_BACKENDS` (same outputs, see the module docstring).
    """

    def __init__(self, in_channels: int, out_channels: int, kernel_size: int, grid: PatchGrid, bias: bool = False,
                 backend: str = DEFAULT_HEX_BACKEND):
        super().__init__()
        if backend not in HEX_BACKENDS:
            raise ValueError(f"HexConv backend must be one of {HEX_BACKENDS}, got {backend!r}")
        self.in_channels, self.out_channels, self.kernel_size = int(in_channels), int(out_channels), int(kernel_size)
        self.backend = backend
        self.n_nodes = grid.n_nodes
        self.conv = hexagdly.Conv2d(in_channels, out_channels, kernel_size, 1, bias=bias)
        rows, cols, (height, width) = grid.hex_array()
        self.array_shape = (height, width)
        self.register_buffer("cells", torch.as_tensor(rows * width + cols, dtype=torch.long), persistent=False)
        taps = hexagdly_taps(kernel_size)
        self._taps = [(t, h, w) for t, h, w, _, _ in taps]
        i, j = grid.coords.T
        sources = np.stack([grid.node_of(i - di, j - dj) for *_, di, dj in taps])  # (T, n)
        self.register_buffer("sources", torch.as_tensor(np.where(sources < 0, grid.n_nodes, sources), dtype=torch.long),
                             persistent=False)
        # axial array: cell (i - min i, j - min j); a tap at offset d sits at (KS - di, KS - dj) of
        # conv2d's (cross-correlation) kernel
        self.axial_shape = (int(i.max() - i.min()) + 1, int(j.max() - j.min()) + 1)
        self.register_buffer("axial_cells", torch.as_tensor((i - i.min()) * self.axial_shape[1] + (j - j.min()),
                                                            dtype=torch.long), persistent=False)
        self._kernel_rows = [kernel_size - di for *_, di, _ in taps]
        self._kernel_cols = [kernel_size - dj for *_, _, dj in taps]

    def reset_parameters(self) -> None:
        """hexagdly's initialization (Kaiming normal per sub-kernel, bias 0.01), as the authors use it."""
        self.conv.init_parameters(False)

    def tap_weights(self) -> torch.Tensor:
        """``(T, C_out, C_in)`` the filter per lattice tap (views of hexagdly's kernels)."""
        return torch.stack([getattr(self.conv, f"kernel{t}")[:, :, h, w] for t, h, w in self._taps])

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if x.shape[-1] != self.n_nodes:
            raise ValueError(f"HexConv expects {self.n_nodes} nodes in the last dimension, got {x.shape[-1]}")
        batch = x.shape[0]
        if self.backend == "hexagdly":
            height, width = self.array_shape
            image = x.new_zeros(batch, x.shape[1], height * width)
            image[:, :, self.cells] = x
            out = self.conv(image.view(batch, x.shape[1], height, width))
            return out.flatten(2)[:, :, self.cells]
        if self.backend == "axial":
            height, width = self.axial_shape
            size = 2 * self.kernel_size + 1
            kernel = x.new_zeros(self.out_channels, self.in_channels, size, size)
            kernel[:, :, self._kernel_rows, self._kernel_cols] = self.tap_weights().to(x.dtype).permute(1, 2, 0)
            # channels-last arrays: oneDNN's convolution is faster on them (benchmarks/bench_cosma.py)
            image = x.new_zeros(batch, height * width, x.shape[1])
            image[:, self.axial_cells] = x.transpose(1, 2)
            image = image.view(batch, height, width, x.shape[1]).permute(0, 3, 1, 2)
            bias = self.conv.bias_tensor.to(x.dtype) if self.conv.bias else None
            out = torch.nn.functional.conv2d(image, kernel.contiguous(memory_format=torch.channels_last), bias,
                                             padding=self.kernel_size)
            out = out.permute(0, 2, 3, 1).reshape(batch, height * width, self.out_channels)
            return out[:, self.axial_cells].transpose(1, 2)
        padded = torch.nn.functional.pad(x, (0, 1))  # node n reads zero
        weights = self.tap_weights().to(x.dtype)
        out = None
        for tap in range(weights.shape[0]):
            term = torch.matmul(weights[tap], padded[:, :, self.sources[tap]])
            out = term if out is None else out + term
        if self.conv.bias:
            out = out + self.conv.bias_tensor.to(x.dtype)[:, None]
        return out

    def extra_repr(self) -> str:
        return (f"{self.in_channels}, {self.out_channels}, kernel_size={self.kernel_size}, nodes={self.n_nodes}, "
                f"array={self.array_shape}, backend={self.backend!r}")
