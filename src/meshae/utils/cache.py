"""Content-keyed on-disk cache of numpy arrays (npz, never pickles).

The key is a SHA-256 over the bytes, dtypes and shapes of the inputs plus a namespace and
parameters, so a cache entry can only be reused for exactly the same content. The stored
file also keeps the key; it is checked on load to rule out a (truncated-name) collision.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from meshae.utils.atomic import atomic_path


def content_hash(*arrays: np.ndarray, params: Mapping[str, Any] | None = None) -> str:
    """SHA-256 hex digest of arrays (contents, dtype, shape) and JSON-serialisable params."""
    digest = hashlib.sha256()
    for array in arrays:
        array = np.ascontiguousarray(array)
        digest.update(str(array.dtype).encode())
        digest.update(str(array.shape).encode())
        digest.update(array.tobytes())
    if params:
        digest.update(json.dumps(params, sort_keys=True, default=str).encode())
    return digest.hexdigest()


class NpzCache:
    """A folder of ``<namespace>-<key>.npz`` files, each a dict of arrays.

    >>> cache = NpzCache(tmp_dir, "eigen")
    >>> arrays = cache.get_or_compute(key, lambda: {"evals": ..., "evecs": ...})
    """

    def __init__(self, directory: str | Path, namespace: str):
        self.directory = Path(directory)
        self.namespace = namespace

    def path_for(self, key: str) -> Path:
        return self.directory / f"{self.namespace}-{key[:32]}.npz"

    def load(self, key: str) -> dict[str, np.ndarray] | None:
        path = self.path_for(key)
        if not path.exists():
            return None
        try:
            with np.load(path, allow_pickle=False) as data:
                if str(data["__key__"]) != key:
                    return None
                return {name: data[name] for name in data.files if name != "__key__"}
        except (OSError, ValueError, KeyError):
            return None  # a corrupt entry is recomputed, never trusted

    def store(self, key: str, arrays: Mapping[str, np.ndarray]) -> Path:
        path = self.path_for(key)
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as handle:
                np.savez(handle, __key__=np.array(key), **arrays)
        return path

    def get_or_compute(
        self, key: str, compute: Callable[[], Mapping[str, np.ndarray]]
    ) -> dict[str, np.ndarray]:
        cached = self.load(key)
        if cached is not None:
            return cached
        arrays = {name: np.asarray(value) for name, value in compute().items()}
        self.store(key, arrays)
        return arrays
