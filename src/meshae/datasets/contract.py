"""The on-disk contract for mesh collections (DESIGN.md, "Data contracts").

A :class:`MeshSequence` is ``T`` frames of one connectivity: ``faces (m, 3) int32`` and
``vertices (T, n, 3) float32`` in ``<name>.npz``, plus a JSON sidecar ``<name>.json`` with
the name, source, units, the split of every frame (``"train"`` / ``"test"``), frame labels and
optional per-frame attributes (e.g. SYN's alpha/beta/gamma, BEAMS' simulation and pattern).
A dataset is a list of sequences (one per connectivity); a collection directory holds one
npz/JSON pair per sequence and an ``index.json`` listing them in order.
Both files are written atomically; loading checks that the two agree.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from meshae.errors import MeshDataError
from meshae.geometry.mesh import Mesh, validate_arrays
from meshae.utils.atomic import atomic_path, atomic_write_text

SPLITS = ("train", "test")
FORMAT_VERSION = 1


@dataclass(eq=False)
class MeshSequence:
    """Frames of one connectivity with their metadata.

    Attributes:
        name: unique within its dataset, used as file stem (``[A-Za-z0-9_.-]``).
        faces: ``(m, 3)`` int32.
        vertices: ``(T, n, 3)`` float32.
        split: ``T`` entries, each ``"train"`` or ``"test"``.
        frame_labels: ``T`` strings naming the frames (e.g. ``"gallop-07"``).
        attributes: per-frame numeric or string lists of length ``T`` (optional).
        source: where the data came from (path, generator and seed, ...).
        units: length unit of the coordinates (``"unknown"`` if not known).
        info: any further JSON-serialisable metadata.
    """

    name: str
    faces: np.ndarray
    vertices: np.ndarray
    split: list[str]
    frame_labels: list[str] | None = None
    attributes: dict[str, list[Any]] = field(default_factory=dict)
    source: str = ""
    units: str = "unknown"
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        vertices = np.asarray(self.vertices)
        if vertices.ndim == 2:
            vertices = vertices[None]
        vertices, faces = validate_arrays(vertices, self.faces, self.source or self.name)
        if vertices.ndim != 3:
            raise MeshDataError(f"vertices must be (T, n, 3), got {vertices.shape}", self.name)
        self.vertices = vertices.astype(np.float32)
        self.faces = faces.astype(np.int32)
        n_frames = self.vertices.shape[0]
        self.split = [str(s) for s in self.split]
        if len(self.split) != n_frames:
            raise MeshDataError(f"split has {len(self.split)} entries for {n_frames} frames", self.name)
        unknown = sorted(set(self.split) - set(SPLITS))
        if unknown:
            raise MeshDataError(f"unknown split labels {unknown}; allowed: {SPLITS}", self.name)
        if self.frame_labels is None:
            self.frame_labels = [f"{self.name}-{t:04d}" for t in range(n_frames)]
        self.frame_labels = [str(label) for label in self.frame_labels]
        if len(self.frame_labels) != n_frames:
            raise MeshDataError(
                f"frame_labels has {len(self.frame_labels)} entries for {n_frames} frames", self.name
            )
        for key, values in self.attributes.items():
            if len(values) != n_frames:
                raise MeshDataError(
                    f"attribute {key!r} has {len(values)} entries for {n_frames} frames", self.name
                )

    @property
    def n_frames(self) -> int:
        return int(self.vertices.shape[0])

    @property
    def n_vertices(self) -> int:
        return int(self.vertices.shape[1])

    def indices(self, split: str) -> np.ndarray:
        """Frame indices of one split."""
        if split not in SPLITS:
            raise ValueError(f"split must be one of {SPLITS}, got {split!r}")
        return np.flatnonzero(np.asarray(self.split) == split)

    def frames(self, split: str | None = None) -> np.ndarray:
        """``(T', n, 3)`` positions of all frames or of one split."""
        return self.vertices if split is None else self.vertices[self.indices(split)]

    def mesh(self, t: int = 0) -> Mesh:
        """Frame ``t`` as a :class:`Mesh`."""
        return Mesh(self.vertices[t], self.faces, name=self.frame_labels[t], source=self.source or None)

    def sidecar(self) -> dict[str, Any]:
        return {
            "format_version": FORMAT_VERSION,
            "name": self.name,
            "source": self.source,
            "units": self.units,
            "n_frames": self.n_frames,
            "n_vertices": self.n_vertices,
            "n_faces": int(self.faces.shape[0]),
            "split": self.split,
            "frame_labels": self.frame_labels,
            "attributes": self.attributes,
            "info": self.info,
        }


def save_sequence(sequence: MeshSequence, directory: str | Path) -> Path:
    """Write ``<name>.npz`` and ``<name>.json`` atomically; return the npz path."""
    directory = Path(directory)
    npz_path = directory / f"{sequence.name}.npz"
    with atomic_path(npz_path) as tmp:
        with open(tmp, "wb") as handle:
            np.savez_compressed(handle, faces=sequence.faces, vertices=sequence.vertices)
    atomic_write_text(directory / f"{sequence.name}.json", json.dumps(sequence.sidecar(), indent=1, default=_json_default))
    return npz_path


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def load_sequence(npz_path: str | Path) -> MeshSequence:
    """Read one sequence written by :func:`save_sequence`; check npz and sidecar agree."""
    npz_path = Path(npz_path)
    json_path = npz_path.with_suffix(".json")
    if not npz_path.exists():
        raise MeshDataError("file not found", npz_path)
    if not json_path.exists():
        raise MeshDataError(f"JSON sidecar {json_path.name} is missing", npz_path)
    try:
        with np.load(npz_path, allow_pickle=False) as data:
            faces, vertices = data["faces"], data["vertices"]
    except KeyError as err:
        raise MeshDataError(f"npz lacks the array {err}", npz_path) from None
    except (OSError, ValueError) as err:
        raise MeshDataError(f"not a readable npz file ({err})", npz_path) from None
    try:
        meta = json.loads(json_path.read_text())
    except json.JSONDecodeError as err:
        raise MeshDataError(f"sidecar is not valid JSON ({err})", json_path) from None
    if meta.get("n_vertices") != vertices.shape[1] or meta.get("n_frames") != vertices.shape[0]:
        raise MeshDataError(
            f"sidecar says {meta.get('n_frames')} frames x {meta.get('n_vertices')} vertices, "
            f"npz holds {vertices.shape[0]} x {vertices.shape[1]}",
            npz_path,
        )
    return MeshSequence(
        name=meta["name"], faces=faces, vertices=vertices, split=meta["split"],
        frame_labels=meta.get("frame_labels"), attributes=meta.get("attributes", {}),
        source=meta.get("source", ""), units=meta.get("units", "unknown"), info=meta.get("info", {}),
    )


def save_collection(sequences: Sequence[MeshSequence], directory: str | Path, info: dict | None = None) -> Path:
    """Write every sequence and an ``index.json`` (written last, so its presence means done)."""
    directory = Path(directory)
    names = [s.name for s in sequences]
    if len(set(names)) != len(names):
        raise ValueError(f"sequence names must be unique, got {names}")
    for sequence in sequences:
        save_sequence(sequence, directory)
    index = {"format_version": FORMAT_VERSION, "sequences": names, "info": info or {}}
    return atomic_write_text(directory / "index.json", json.dumps(index, indent=1, default=_json_default))


def load_collection(directory: str | Path) -> list[MeshSequence]:
    """Read a collection written by :func:`save_collection`, in index order."""
    directory = Path(directory)
    index_path = directory / "index.json"
    if not index_path.exists():
        raise MeshDataError("not a prepared mesh collection (index.json missing)", directory)
    index = json.loads(index_path.read_text())
    return [load_sequence(directory / f"{name}.npz") for name in index["sequences"]]
