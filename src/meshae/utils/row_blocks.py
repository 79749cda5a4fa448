"""Running a compiled row kernel on ``torch.get_num_threads()`` blocks of rows in Python threads.

The numba kernels of :mod:`meshae.nn.diffusionnet` and :mod:`meshae.nn.losses` are compiled with
``nogil=True`` and no ``numba.prange``: numba's OpenMP layer would reset torch's thread count (the
two share libgomp), so the row blocks run in a thread pool of ours instead, one block in the
calling thread.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from typing import Callable

import torch

__all__ = ["run_row_blocks"]

_POOL: tuple[int, ThreadPoolExecutor] | None = None


def _pool() -> ThreadPoolExecutor:
    """A thread pool for the kernels' row blocks (a new one after a fork)."""
    global _POOL
    if _POOL is None or _POOL[0] != os.getpid():
        _POOL = (os.getpid(), ThreadPoolExecutor(max_workers=max(1, (os.cpu_count() or 2) - 1)))
    return _POOL[1]


def run_row_blocks(kernel: Callable, arrays: tuple, rows: int, min_rows_per_block: int) -> None:
    """Call ``kernel(*arrays, start, stop)`` on consecutive row ranges covering ``0:rows``, at most
    ``torch.get_num_threads()`` of them and none shorter than ``min_rows_per_block`` (but one)."""
    blocks = max(1, min(torch.get_num_threads(), rows // max(1, min_rows_per_block)))
    bounds = [rows * b // blocks for b in range(blocks + 1)]
    others = [_pool().submit(kernel, *arrays, start, stop) for start, stop in zip(bounds[1:-1], bounds[2:])]
    kernel(*arrays, bounds[0], bounds[1])
    for future in others:
        future.result()
