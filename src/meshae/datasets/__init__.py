"""Datasets: generators (SYN, BEAMS), loaders (GALLOP, FAUST, SCAPE, folders of meshes),
splits, and the on-disk contract (npz + JSON sidecar)."""

from meshae.datasets.contract import (
    MeshSequence, save_sequence, load_sequence, save_collection, load_collection,
)
from meshae.datasets.readers import read_mesh, read_sequence
from meshae.datasets.registry import DATASETS, load_dataset, prepare_dataset

__all__ = [
    "MeshSequence", "save_sequence", "load_sequence", "save_collection", "load_collection",
    "read_mesh", "read_sequence", "DATASETS", "load_dataset", "prepare_dataset",
]
