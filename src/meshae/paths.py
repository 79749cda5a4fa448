"""Where data, caches and results live.

One setting locates the real meshes shared with the project (GALLOP, ...): the environment
variable ``MESHAE_SHARED_DATA``, defaulting to ``../shared/data`` beside the repository root.
User downloads go under ``data/raw/<dataset>/``; caches under ``data/cache`` (override with
``MESHAE_CACHE``); nothing is ever written into the shared folder.
"""

from __future__ import annotations

import os
from pathlib import Path

SHARED_DATA_ENV = "MESHAE_SHARED_DATA"
CACHE_ENV = "MESHAE_CACHE"


def project_root() -> Path:
    """The repository root (``src/meshae/paths.py`` -> two levels up from ``src``)."""
    return Path(__file__).resolve().parents[2]


def shared_data_dir() -> Path:
    """The folder holding the shared real meshes (may not exist on a user's fresh clone)."""
    override = os.environ.get(SHARED_DATA_ENV)
    if override:
        return Path(override).expanduser().resolve()
    return (project_root().parent / "shared" / "data").resolve()


def raw_data_dir(dataset: str | None = None) -> Path:
    """``data/raw`` (or ``data/raw/<dataset>``) under the repository root."""
    base = project_root() / "data" / "raw"
    return base if dataset is None else base / dataset


def cache_dir() -> Path:
    """Directory for content-keyed caches (eigenbases, operators, remeshing)."""
    override = os.environ.get(CACHE_ENV)
    path = Path(override).expanduser() if override else project_root() / "data" / "cache"
    path.mkdir(parents=True, exist_ok=True)
    return path
