"""The dataset registry: one name per dataset, JSON-friendly keyword parameters.

``load_dataset(name, **params)`` returns the dataset as a list of
:class:`~meshae.datasets.contract.MeshSequence` (one per connectivity);
``prepare_dataset(name, out_dir, **params)`` writes it with
:func:`~meshae.datasets.contract.save_collection` (``index.json`` records the dataset name and
parameters). Names (§7.1):

========== ============================================================================
syn        SYN generator, :func:`meshae.datasets.syn.make_syn` (§7.1.4)
beams      BEAMS generator standing in for TRUCK, :func:`meshae.datasets.beams.make_beams`
gallop     GALLOP irregular, :func:`meshae.datasets.gallop.load_gallop` (§7.1.1)
gallop_sr  GALLOP semi-regular r4, :func:`meshae.datasets.gallop.load_gallop_semiregular`
faust      FAUST, :func:`meshae.datasets.humans.load_faust` (§7.1.2)
scape      SCAPE, :func:`meshae.datasets.humans.load_scape` (§7.1.2)
folder     any folder of meshes, :func:`meshae.datasets.folder.load_folder`
========== ============================================================================

Real datasets take ``root=None``: then the shared data folder
(:func:`meshae.paths.shared_data_dir`, ``MESHAE_SHARED_DATA``) ``/<dataset>`` is used if it
exists, else ``data/raw/<dataset>``; when neither holds the files a
:class:`FileNotFoundError` says where they were looked for and how to provide them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from collections.abc import Mapping, Sequence
from typing import Any, Callable

from meshae.datasets.beams import make_beams
from meshae.datasets.contract import MeshSequence, save_collection
from meshae.datasets.folder import load_folder
from meshae.datasets.gallop import load_gallop, load_gallop_semiregular
from meshae.datasets.humans import load_faust, load_scape
from meshae.datasets.syn import make_syn
from meshae.paths import SHARED_DATA_ENV, raw_data_dir, shared_data_dir


@dataclass(frozen=True)
class DatasetSpec:
    """A registered dataset: its loader and, for real data, the folder name it lives in."""

    loader: Callable[..., list[MeshSequence]]
    description: str
    data_folder: str | None = None  # None: generated, needs no files
    how_to_get: str = ""


DATASETS: dict[str, DatasetSpec] = {
    "syn": DatasetSpec(make_syn, "SYN: bent triangles, 625 x 153 vertices (§7.1.4)"),
    "beams": DatasetSpec(make_beams, "BEAMS: generated crushed thin-walled beams, TRUCK stand-in (§7.1.3)"),
    "gallop": DatasetSpec(load_gallop, "GALLOP irregular horse/camel/elephant (§7.1.1)", "gallop",
                          "Sumner & Popovic's deformation-transfer data (<animal>-gallop-NN.obj per animal folder)"),
    "gallop_sr": DatasetSpec(load_gallop_semiregular, "GALLOP semi-regular r4 frames (CoSMA input)", "gallop",
                             "semiregular/<animal>_gallop_r4.npz as in the shared data (SOURCES.md 1c)"),
    "faust": DatasetSpec(load_faust, "FAUST registrations, 10 individuals x 10 poses (§7.1.2)", "faust",
                         "FAUST may not be redistributed: download it from the MPI (faust.is.tue.mpg.de) "
                         "and copy training/registrations/tr_reg_*.ply"),
    "scape": DatasetSpec(load_scape, "SCAPE, 71 poses of one individual (§7.1.2)", "scape",
                         "the 71 SCAPE meshes mesh000.ply ... mesh070.ply"),
    "folder": DatasetSpec(load_folder, "any folder of OBJ/PLY/OFF/STL meshes (param root required)"),
}


def default_root(folder: str, how_to_get: str = "") -> Path:
    """``<shared data>/<folder>`` if it exists, else ``data/raw/<folder>`` if it exists.

    Raises:
        FileNotFoundError: neither exists; the message says how to provide the files.
    """
    candidates = [shared_data_dir() / folder, raw_data_dir(folder)]
    for candidate in candidates:
        if candidate.is_dir():
            return candidate
    hint = f" ({how_to_get})" if how_to_get else ""
    raise FileNotFoundError(
        f"{folder} data not found; looked in {candidates[0]} and {candidates[1]}. Put the files{hint} under "
        f"data/raw/{folder}/, point {SHARED_DATA_ENV} at a folder holding {folder}/, or pass root=..."
    )


def _plain(value: Any, paths_as_str: bool = False) -> Any:
    """Plain Python values for config containers (Hydra's ListConfig / DictConfig)."""
    if isinstance(value, Path):
        return str(value) if paths_as_str else value
    if isinstance(value, (str, bytes, int, float, bool)) or value is None:
        return value
    if isinstance(value, Mapping):
        return {str(k): _plain(v, paths_as_str) for k, v in value.items()}
    if isinstance(value, Sequence):
        return [_plain(v, paths_as_str) for v in value]
    return value


def _spec(name: str) -> DatasetSpec:
    if name not in DATASETS:
        raise ValueError(f"unknown dataset {name!r}; available: {', '.join(sorted(DATASETS))}")
    return DATASETS[name]


def load_dataset(name: str, **params: Any) -> list[MeshSequence]:
    """Load or generate dataset ``name`` with its keyword parameters (module docstring)."""
    spec = _spec(name)
    params = {key: _plain(value) for key, value in params.items()}
    if spec.data_folder is not None and params.get("root") is None:
        params["root"] = default_root(spec.data_folder, spec.how_to_get)
    if name == "folder" and params.get("root") is None:
        raise ValueError("dataset 'folder' needs root=<folder of meshes>")
    return spec.loader(**params)


def load_sequence(name: str, sequence: str, **params: Any) -> MeshSequence:
    """The sequence (shape) ``sequence`` of dataset ``name``; for GALLOP only that animal is read."""
    params = dict(params)
    if name == "gallop":
        params["animals"] = [sequence]
    sequences = {s.name: s for s in load_dataset(name, **params)}
    if sequence not in sequences:
        raise ValueError(f"dataset {name!r} has no sequence {sequence!r}; it has {sorted(sequences)}")
    return sequences[sequence]


def prepare_dataset(name: str, out_dir: str | Path, **params: Any) -> Path:
    """Load dataset ``name`` and write it to ``out_dir`` as a collection; return ``out_dir``."""
    sequences = load_dataset(name, **params)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    recorded = {key: _plain(value, paths_as_str=True) for key, value in params.items()}
    save_collection(sequences, out_dir, info={"dataset": name, "params": recorded})
    return out_dir
