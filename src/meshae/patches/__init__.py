"""Semi-regular patches (§5.2): extraction, centring, reassembly; the padded patch lattice with
its rotations and pooling maps (:mod:`.grid`); the padding of Algorithm 2 (:mod:`.padding`)."""

from meshae.patches.extract import assemble_patches, centre_patches, extract_patches, patch_multiplicity
from meshae.patches.grid import (
    HEX_DIRECTIONS,
    LinearMap,
    PatchGrid,
    PatchHierarchy,
    patch_grid,
    patch_hierarchy,
    pooling_map,
    unpooling_map,
)
from meshae.patches.padding import PatchPadding, pad_patches, padding_tensors, patch_padding

__all__ = [
    "extract_patches",
    "assemble_patches",
    "patch_multiplicity",
    "centre_patches",
    "HEX_DIRECTIONS",
    "LinearMap",
    "PatchGrid",
    "PatchHierarchy",
    "patch_grid",
    "patch_hierarchy",
    "pooling_map",
    "unpooling_map",
    "PatchPadding",
    "patch_padding",
    "pad_patches",
    "padding_tensors",
]
