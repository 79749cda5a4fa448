"""GALLOP: the galloping horse, camel and elephant of Sumner & Popović 2004 (§7.1.1).

Two sources are read (see ``shared/data/SOURCES.md``):

* the shared ``.npz`` files ``<root>/irregular/{horse_gallop, elephant_gallop,
  camel_gallop_derived}.npz`` (``vertices (48, n, 3)`` float32, ``faces`` 0-based,
  ``frame_ids``, ``norm_min``, ``norm_max``, ``scale_to_sumner``). The camel frames there are
  **derived** (rebuilt from the semi-regular frames, SOURCES.md 1d): their sequences carry
  ``info["derived"] = True`` and the word "derived" in ``source``;
* folders of OBJ frames in the original layouts: Sumner's ``<animal>-gallop-NN.obj`` (an
  optional ``<animal>-gallop-reference.obj`` is not a frame; its path goes into ``info``) and
  CraGL's numbered files ``0001.obj`` ... / ``1.obj`` ..., ordered by number
  (:func:`load_gallop_obj_folder`).

The semi-regular CoSMA input frames ``<root>/semiregular/<animal>_gallop_r4.npz`` (refinement
level 4 of a coarse base mesh, F = base F x 4^4) are read by :func:`load_gallop_semiregular`.

**Split**: the first ``round(0.7 T)`` frames are training, the rest test ("I use the first 70% of
the galloping sequences for training", §7.1.1): 34 train / 14 test of 48 — §8.2.1 counts "34
training shapes" per animal, so 70% of 48 = 33.6 is rounded, not truncated.

Coordinates are returned as stored (CraGL's rescaled coordinates for horse and elephant,
Sumner's for the derived camel); ``info["scale_to_sumner"]`` converts to Sumner's, and
``info["norm_min"] / ["norm_max"]`` are the global min/max of Sumner's sequence used by the
min-max normalization ``2 (x - min) / (max - min) - 1`` (which cancels the uniform scale).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Sequence

import numpy as np

from meshae.datasets.contract import MeshSequence
from meshae.datasets.folder import mesh_files, natural_key
from meshae.datasets.readers import read_mesh, read_sequence
from meshae.errors import MeshDataError

ANIMALS = ("horse", "camel", "elephant")


def gallop_split(n_frames: int, train_fraction: float = 0.7) -> list[str]:
    """The first ``round(train_fraction * T)`` frames train, the rest test (34 / 14 of 48, §8.2.1)."""
    if not 0.0 <= train_fraction <= 1.0:
        raise ValueError(f"train_fraction must lie in [0, 1], got {train_fraction}")
    n_train = int(np.floor(train_fraction * n_frames + 0.5))
    return ["train"] * n_train + ["test"] * (n_frames - n_train)

TRAIN_FRACTION = 0.7
REFINEMENT_LEVEL = 4


def _check_animals(animals: Sequence[str]) -> list[str]:
    animals = [animals] if isinstance(animals, str) else list(animals)
    unknown = [a for a in animals if a not in ANIMALS]
    if unknown:
        raise ValueError(f"unknown GALLOP animals {unknown}; available: {list(ANIMALS)}")
    return animals


def _read_npz(path: Path) -> dict[str, np.ndarray]:
    try:
        with np.load(path, allow_pickle=False) as data:
            return {key: data[key] for key in data.files}
    except (OSError, ValueError) as err:
        raise MeshDataError(f"not a readable npz file ({err})", path) from None


def _scalar(data: dict[str, np.ndarray], key: str) -> float | None:
    return float(data[key]) if key in data else None


def load_gallop_npz(path: str | Path, name: str, train_fraction: float = TRAIN_FRACTION) -> MeshSequence:
    """One animal from a shared irregular ``.npz`` file (module docstring)."""
    path = Path(path)
    data = _read_npz(path)
    missing = [k for k in ("vertices", "faces") if k not in data]
    if missing:
        raise MeshDataError(f"npz lacks the arrays {missing}", path)
    derived = "derived" in path.stem
    n_frames = data["vertices"].shape[0]
    frame_ids = data["frame_ids"].tolist() if "frame_ids" in data else list(range(1, n_frames + 1))
    return MeshSequence(
        name=name, faces=data["faces"], vertices=data["vertices"],
        split=gallop_split(n_frames, train_fraction),
        frame_labels=[f"{name}-gallop-{i:02d}" for i in frame_ids],
        attributes={"frame_id": frame_ids},
        source=f"{path}{' (derived: rebuilt from the semi-regular frames, SOURCES.md 1d)' if derived else ''}",
        units="unknown",
        info={
            "dataset": "gallop", "animal": name, "derived": derived, "train_fraction": train_fraction,
            "norm_min": _scalar(data, "norm_min"), "norm_max": _scalar(data, "norm_max"),
            "scale_to_sumner": _scalar(data, "scale_to_sumner"),
        },
    )


_SUMNER = re.compile(r"^(?P<animal>[a-z]+)-gallop-(?P<num>\d+)$", re.IGNORECASE)


def gallop_frame_files(folder: str | Path) -> tuple[list[Path], list[int], Path | None]:
    """Frame files of a Sumner (``<a>-gallop-NN.obj``) or CraGL (``0001.obj``, ``1.obj``) folder.

    Returns the files ordered by frame number, the numbers, and the reference pose (or None).
    """
    folder = Path(folder)
    objs = [p for p in mesh_files(folder) if p.suffix.lower() == ".obj"]
    reference = next((p for p in objs if p.stem.lower().endswith("-gallop-reference")), None)
    numbered: list[tuple[int, Path]] = []
    for p in objs:
        match = _SUMNER.match(p.stem)
        if match:
            numbered.append((int(match["num"]), p))
        elif p.stem.isdigit():
            numbered.append((int(p.stem), p))
    numbered.sort(key=lambda item: (item[0], natural_key(item[1].name)))
    return [p for _, p in numbered], [n for n, _ in numbered], reference


def load_gallop_obj_folder(
    folder: str | Path, name: str | None = None, train_fraction: float = TRAIN_FRACTION
) -> MeshSequence:
    """A galloping sequence from a folder of OBJ frames (Sumner or CraGL naming, module docstring)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"GALLOP frame folder {folder} does not exist")
    files, numbers, reference = gallop_frame_files(folder)
    if not files:
        raise MeshDataError(
            "no GALLOP frames found (expected <animal>-gallop-NN.obj or numbered 0001.obj / 1.obj files)", folder
        )
    if name is None:
        match = _SUMNER.match(files[0].stem)
        name = match["animal"].lower() if match else re.sub(r"[-_]?gallop$", "", folder.name.lower()) or folder.name
    faces, frames = read_sequence(files)
    return MeshSequence(
        name=name, faces=faces, vertices=frames, split=gallop_split(len(files), train_fraction),
        frame_labels=[f"{name}-gallop-{n:02d}" for n in numbers], attributes={"frame_id": numbers},
        source=str(folder), units="unknown",
        info={
            "dataset": "gallop", "animal": name, "derived": False, "train_fraction": train_fraction,
            "files": [p.name for p in files], "reference": None if reference is None else str(reference),
        },
    )


def _find_irregular(root: Path, animal: str) -> tuple[str, Path] | None:
    for stem in (f"{animal}_gallop", f"{animal}_gallop_derived"):
        for base in (root / "irregular", root):
            if (base / f"{stem}.npz").is_file():
                return "npz", base / f"{stem}.npz"
    for folder in (root / "irregular" / f"{animal}-gallop", root / f"{animal}-gallop", root / animal):
        if folder.is_dir() and gallop_frame_files(folder)[0]:
            return "obj", folder
    return None


def load_gallop(
    root: str | Path, animals: Sequence[str] = ANIMALS, train_fraction: float = TRAIN_FRACTION
) -> list[MeshSequence]:
    """GALLOP's irregular sequences, named ``horse``, ``camel``, ``elephant`` (§7.1.1).

    For every animal the first match is used: ``<root>/irregular/<a>_gallop.npz``,
    ``<a>_gallop_derived.npz`` (also directly in ``root``), then OBJ folders
    ``<root>/irregular/<a>-gallop/``, ``<root>/<a>-gallop/``, ``<root>/<a>/``.

    Raises:
        FileNotFoundError: an animal's data is in none of those places.
    """
    root = Path(root)
    sequences = []
    for animal in _check_animals(animals):
        found = _find_irregular(root, animal)
        if found is None:
            raise FileNotFoundError(
                f"GALLOP {animal}: no {animal}_gallop.npz / {animal}_gallop_derived.npz under {root}/irregular "
                f"and no OBJ frames in {root}/{animal}-gallop or {root}/{animal}; put Sumner's "
                f"{animal}-gallop-NN.obj files in data/raw/gallop/{animal}/ or set MESHAE_SHARED_DATA"
            )
        kind, path = found
        sequences.append(load_gallop_npz(path, animal, train_fraction) if kind == "npz"
                         else load_gallop_obj_folder(path, animal, train_fraction))
    return sequences


def gallop_semiregular_files(root: str | Path, animal: str) -> dict[str, Path]:
    """Paths of an animal's semi-regular frames npz, base mesh and templates (SOURCES.md 1c)."""
    root = Path(root) / "semiregular"
    folder = root / animal
    return {
        "frames": root / f"{animal}_gallop_r4.npz",
        "base_mesh": folder / f"mesh_{animal}_remesh_exp_r4_coarsenfinal.obj",
        "template": folder / f"{animal}_remesh_exp_r4_coarsenfinal_refinelevel_4.obj",
        "template_projected": folder / f"{animal}_remesh_exp_r4_coarsenfinal_refinelevel_4_proj2ref_igl.obj",
    }


def load_gallop_semiregular(
    root: str | Path, animals: Sequence[str] = ANIMALS, train_fraction: float = TRAIN_FRACTION
) -> list[MeshSequence]:
    """The semi-regular (refinement level 4) GALLOP frames of CoSMA, named ``<animal>_sr4``.

    Frames are in normalized coordinates (range about [-1, 1]); ``info`` names the base mesh
    and templates and, when the base mesh file is present, its face count
    (``n_base_faces``; the frames have ``4^4 = 256`` times as many faces).

    Raises:
        FileNotFoundError: an animal's ``<animal>_gallop_r4.npz`` is missing.
    """
    root = Path(root)
    sequences = []
    for animal in _check_animals(animals):
        files = gallop_semiregular_files(root, animal)
        if not files["frames"].is_file():
            raise FileNotFoundError(
                f"GALLOP semi-regular {animal}: {files['frames']} not found; it comes with the shared data "
                "(set MESHAE_SHARED_DATA) or is made by remeshing the irregular frames"
            )
        data = _read_npz(files["frames"])
        n_frames = data["vertices"].shape[0]
        frame_ids = data["frame_ids"].tolist() if "frame_ids" in data else list(range(n_frames))
        n_base_faces = read_mesh(files["base_mesh"]).n_faces if files["base_mesh"].is_file() else None
        sequences.append(
            MeshSequence(
                name=f"{animal}_sr{REFINEMENT_LEVEL}", faces=data["faces"], vertices=data["vertices"],
                split=gallop_split(n_frames, train_fraction),
                frame_labels=[f"{animal}-gallop-sr-{i:02d}" for i in frame_ids],
                # SR frame gallop-(k-1) is irregular frame k (SOURCES.md 1a, frame mapping).
                attributes={"frame_id": frame_ids, "irregular_frame_id": [i + 1 for i in frame_ids]}, source=str(files["frames"]), units="normalized [-1, 1]",
                info={
                    "dataset": "gallop_sr", "animal": animal, "refinement_level": REFINEMENT_LEVEL,
                    "train_fraction": train_fraction, "n_base_faces": n_base_faces,
                    "norm_min": _scalar(data, "norm_min"), "norm_max": _scalar(data, "norm_max"),
                    **{key: str(path) for key, path in files.items() if key != "frames" and path.is_file()},
                },
            )
        )
    return sequences


def load_gallop_reference_pose(root: str | Path, animal: str, faces: np.ndarray) -> np.ndarray:
    """The GALLOP reference pose ``<root>/reference/<a>/<a>-gallop-reference.obj`` (Sumner's
    coordinates), checked to share ``faces`` with the animal's sequence.

    Raises:
        MeshDataError: the file's faces differ from ``faces`` (naming the file).
    """
    _check_animals([animal])
    path = Path(root) / "reference" / animal / f"{animal}-gallop-reference.obj"
    mesh = read_mesh(path)
    if mesh.faces.shape != np.asarray(faces).shape or not np.array_equal(mesh.faces, faces):
        raise MeshDataError("reference pose does not share the sequence's faces", path)
    return mesh.vertices


def load_gallop_authors_reference_template(
    root: str | Path, semiregular: MeshSequence, faces: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(irregular reference pose, the authors' SR vertices of it, their faces)`` for one animal:
    the pair whose projection parametrizes the authors' SR frames (``semiregular``, from
    :func:`load_gallop_semiregular`) on the irregular mesh (``faces``), as the camel's frames were
    derived (SOURCES.md 1d) and as Table 7.1 measures their frames (``..._proj2ref_igl.obj``)."""
    animal = semiregular.info["animal"]
    template = read_mesh(semiregular.info["template_projected"])
    if len(template.vertices) != semiregular.n_vertices:
        raise MeshDataError(f"the SR template has {len(template.vertices)} vertices, the {animal} SR frames "
                            f"{semiregular.n_vertices}", semiregular.info["template_projected"])
    return load_gallop_reference_pose(root, animal, faces), template.vertices, template.faces
