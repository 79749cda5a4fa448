"""Datasets: generators (SYN, BEAMS), loaders (GALLOP, FAUST, SCAPE, folders of meshes),
splits, and the on-disk contract (npz + JSON sidecar)."""

from meshae.datasets.contract import (
    MeshSequence, save_sequence, load_sequence, save_collection, load_collection,
)

__all__ = ["MeshSequence", "save_sequence", "load_sequence", "save_collection", "load_collection"]
