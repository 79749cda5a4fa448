"""Semi-regular patches (§5.2): extraction, centring, reassembly (and, with CoSMA, padding,
rotations, pooling index maps)."""

from meshae.patches.extract import assemble_patches, centre_patches, extract_patches, patch_multiplicity

__all__ = ["extract_patches", "assemble_patches", "patch_multiplicity", "centre_patches"]
