"""Semi-regular remeshing (chapter 6): coarsening (§6.1), subdivision (§6.2), fitting, projection."""

from meshae.remesh.coarsen import CoarseningResult, coarsen
from meshae.remesh.subdivide import SemiRegularMesh, check_semiregular, subdivide

__all__ = ["CoarseningResult", "coarsen", "SemiRegularMesh", "check_semiregular", "subdivide"]

# Projection and parametrization (§6.2.4, §7.2 iii): numpy/libigl only.
from meshae.remesh.parametrize import BarycentricMap, Parametrization, parametrize, sr_to_ir, transfer_to_frames
from meshae.remesh.project import SurfaceProjection, project_to_surface

# Fitting and the pipeline need torch: imported on first use, so `import meshae.remesh` stays light.
_LAZY = {
    "FitConfig": "meshae.remesh.fit", "FitTarget": "meshae.remesh.fit", "FitResult": "meshae.remesh.fit",
    "fit_semiregular": "meshae.remesh.fit", "fit_vertices": "meshae.remesh.fit",
    "RemeshConfig": "meshae.remesh.pipeline", "RemeshResult": "meshae.remesh.pipeline",
    "SequenceRemeshing": "meshae.remesh.pipeline", "remesh_mesh": "meshae.remesh.pipeline",
    "remesh_sequence": "meshae.remesh.pipeline", "save_remeshing": "meshae.remesh.pipeline",
    "load_remeshing": "meshae.remesh.pipeline",
}
__all__ += [
    "BarycentricMap", "Parametrization", "parametrize", "sr_to_ir", "transfer_to_frames",
    "SurfaceProjection", "project_to_surface", *_LAZY,
]


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'meshae.remesh' has no attribute {name!r}")
