"""Geometry core: the Mesh type, topology, normalization, Laplacians, spectral bases,
geodesics, descriptors and metrics. Knows nothing of neural models, files or configs."""

from meshae.geometry.mesh import Mesh, validate_arrays

__all__ = ["Mesh", "validate_arrays"]

# --- metrics: distances between meshes (§2.2.1) and the reconstruction error (eq. 8.1)
from meshae.geometry.metrics import (
    chamfer_distance,
    hausdorff_distance,
    mesh_chamfer_distance,
    point_to_surface_distance,
    reconstruction_error,
    remeshing_hausdorff,
    sample_surface,
    sinkhorn_ot_distance,
    sinkhorn_ot_points,
    vertex_mse,
)

__all__ += [
    "chamfer_distance",
    "hausdorff_distance",
    "mesh_chamfer_distance",
    "point_to_surface_distance",
    "reconstruction_error",
    "remeshing_hausdorff",
    "sample_surface",
    "sinkhorn_ot_distance",
    "sinkhorn_ot_points",
    "vertex_mse",
]
