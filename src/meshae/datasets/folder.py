"""Generic loader for a folder of meshes, and the frame splits shared by all loaders.

Two layouts are understood (:func:`load_folder`):

* **flat** — mesh files (OBJ, PLY, OFF, STL, mixed) directly in ``root``: the files are read
  in natural order (``frame2`` before ``frame10``) and grouped by connectivity; files with the
  same vertex count and the same face array form one :class:`MeshSequence` (a mesh collection
  in 1-to-1 correspondence, §7.1), so a folder with several connectivities gives several
  sequences, in order of their first file.
* **sequences** — no mesh files in ``root`` but subfolders that hold them: one sequence per
  subfolder (natural order of the subfolder names); every file of a subfolder must share the
  first file's connectivity, else :class:`MeshDataError` names the offending file.

Splits (``split=``): ``"all_train"``; ``"last_fraction"`` — the last ``fraction`` of every
sequence's frames are test (temporal split, as GALLOP's "first 70% train", §7.1.1); ``"random"``
— ``round(fraction * T)`` frames of every sequence drawn as test with ``numpy`` seed ``seed``.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from meshae.datasets.contract import MeshSequence
from meshae.datasets.readers import MESH_EXTENSIONS, read_mesh, read_sequence
from meshae.errors import MeshDataError

FOLDER_SPLITS = ("all_train", "last_fraction", "random")
_NAME_UNSAFE = re.compile(r"[^A-Za-z0-9_.-]+")


def natural_key(text: str) -> list:
    """Sort key that orders embedded numbers numerically (``"2.obj"`` before ``"10.obj"``)."""
    return [int(part) if part.isdigit() else part.lower() for part in re.split(r"(\d+)", text)]


def safe_name(text: str) -> str:
    """A sequence name usable as a file stem (``[A-Za-z0-9_.-]``)."""
    name = _NAME_UNSAFE.sub("_", text).strip("_.-")
    return name or "mesh"


def n_train_frames(n_frames: int, train_fraction: float) -> int:
    """``int(train_fraction * T)``, robust to float round-off (0.7 * 30 gives 21, not 20)."""
    if not 0.0 <= train_fraction <= 1.0:
        raise ValueError(f"train_fraction must lie in [0, 1], got {train_fraction}")
    return int(np.floor(train_fraction * n_frames + 1e-9))


def temporal_split(n_frames: int, train_fraction: float) -> list[str]:
    """First ``int(train_fraction * T)`` frames ``"train"``, the rest ``"test"``."""
    n_train = n_train_frames(n_frames, train_fraction)
    return ["train"] * n_train + ["test"] * (n_frames - n_train)


def random_split(n_frames: int, test_fraction: float, seed: int) -> list[str]:
    """``round(test_fraction * T)`` frames drawn as ``"test"`` with ``default_rng(seed)``."""
    if not 0.0 <= test_fraction <= 1.0:
        raise ValueError(f"test fraction must lie in [0, 1], got {test_fraction}")
    n_test = int(round(test_fraction * n_frames))
    split = np.full(n_frames, "train", dtype=object)
    split[np.random.default_rng(seed).choice(n_frames, size=n_test, replace=False)] = "test"
    return split.tolist()


def make_split(n_frames: int, split: str, fraction: float, seed: int) -> list[str]:
    """The split labels of one sequence for a folder ``split`` mode (see module docstring)."""
    if split == "all_train":
        return ["train"] * n_frames
    if split == "last_fraction":
        return temporal_split(n_frames, 1.0 - fraction)
    if split == "random":
        return random_split(n_frames, fraction, seed)
    raise ValueError(f"unknown split {split!r}; choose one of {FOLDER_SPLITS}")


def mesh_files(folder: Path) -> list[Path]:
    """Mesh files (by extension) directly in ``folder``, in natural order."""
    files = [p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in MESH_EXTENSIONS]
    return sorted(files, key=lambda p: natural_key(p.name))


def _group_name(files: list[Path], used: set[str], fallback: str) -> str:
    """The first file's stem without its frame number (``horse-gallop-01`` -> ``horse-gallop``)."""
    stem = re.sub(r"[-_.]*\d+$", "", files[0].stem) or fallback
    base = safe_name(stem)
    name, k = base, 1
    while name in used:
        name, k = f"{base}_{k}", k + 1
    used.add(name)
    return name


def load_folder(
    root: str | Path, split: str = "all_train", fraction: float = 0.3, seed: int = 0
) -> list[MeshSequence]:
    """Load a folder of meshes (flat: grouped by connectivity; or one subfolder per sequence).

    Args:
        root: the folder.
        split: ``"all_train"``, ``"last_fraction"`` or ``"random"`` (module docstring).
        fraction: the test fraction for ``"last_fraction"`` and ``"random"``.
        seed: seed of the ``"random"`` split (sequence ``k`` uses ``seed + k``).

    Raises:
        FileNotFoundError: ``root`` does not exist.
        MeshDataError: no mesh files, or an unreadable file (named).
    """
    root = Path(root)
    if split not in FOLDER_SPLITS:
        raise ValueError(f"unknown split {split!r}; choose one of {FOLDER_SPLITS}")
    if not root.is_dir():
        raise FileNotFoundError(f"mesh folder {root} does not exist")
    files = mesh_files(root)
    used: set[str] = set()
    groups: list[tuple[str, np.ndarray, np.ndarray, list[Path]]] = []
    if files:
        by_connectivity: dict[tuple, int] = {}
        meshes = [read_mesh(p) for p in files]
        members: list[list[int]] = []
        for i, mesh in enumerate(meshes):
            key = (mesh.n_vertices, mesh.faces.shape[0], mesh.faces.tobytes())
            if key not in by_connectivity:
                by_connectivity[key] = len(members)
                members.append([])
            members[by_connectivity[key]].append(i)
        for group in members:
            group_files = [files[i] for i in group]
            frames = np.stack([meshes[i].vertices for i in group])
            groups.append((_group_name(group_files, used, root.name), meshes[group[0]].faces, frames, group_files))
    else:
        subfolders = sorted((p for p in root.iterdir() if p.is_dir()), key=lambda p: natural_key(p.name))
        for sub in subfolders:
            sub_files = mesh_files(sub)
            if not sub_files:
                continue
            faces, frames = read_sequence(sub_files)
            name = safe_name(sub.name)
            while name in used:
                name += "_"
            used.add(name)
            groups.append((name, faces, frames, sub_files))
    if not groups:
        raise MeshDataError(
            f"no mesh files ({', '.join(MESH_EXTENSIONS)}) found in the folder or its subfolders", root
        )
    return [
        MeshSequence(
            name=name, faces=faces, vertices=frames,
            split=make_split(len(group_files), split, fraction, seed + k),
            frame_labels=[p.stem for p in group_files],
            source=str(root),
            info={"files": [str(p.relative_to(root)) for p in group_files], "split": split, "fraction": fraction},
        )
        for k, (name, faces, frames, group_files) in enumerate(groups)
    ]
