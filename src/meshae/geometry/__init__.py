"""Geometry core: the Mesh type, topology, normalization, Laplacians, spectral bases,
geodesics, descriptors and metrics. Knows nothing of neural models, files or configs."""

from meshae.geometry.mesh import Mesh, validate_arrays

__all__ = ["Mesh", "validate_arrays"]
