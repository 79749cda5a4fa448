"""Shared test fixtures.

Real meshes are found through :func:`meshae.paths.shared_data_dir` (``MESHAE_SHARED_DATA``,
default ``../shared/data``); tests that need them are skipped with the reason where absent.
Caches are redirected to a per-session temporary folder so tests never write into the repo's
``data/cache`` nor into the shared folder.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from meshae.paths import shared_data_dir


@pytest.fixture(scope="session", autouse=True)
def _isolated_cache(tmp_path_factory):
    cache = tmp_path_factory.mktemp("meshae-cache")
    old = os.environ.get("MESHAE_CACHE")
    os.environ["MESHAE_CACHE"] = str(cache)
    yield cache
    if old is None:
        os.environ.pop("MESHAE_CACHE", None)
    else:
        os.environ["MESHAE_CACHE"] = old


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The shared real-data folder, or skip: the real meshes are not on this machine."""
    path = shared_data_dir()
    if not (path / "gallop").is_dir():
        pytest.skip(f"shared real meshes not found at {path} (set MESHAE_SHARED_DATA)")
    return path


@pytest.fixture(scope="module")
def one_torch_thread():
    """One torch intra-op thread for a test module, restored afterwards: on a busy 2-core
    machine two threads straggle (5-15x slower for the CoSMA layers, benchmarks/bench_cosma.py)."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)
