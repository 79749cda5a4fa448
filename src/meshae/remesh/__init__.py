"""Semi-regular remeshing (chapter 6): coarsening (§6.1), subdivision (§6.2), fitting, projection."""

from meshae.remesh.coarsen import CoarseningResult, coarsen
from meshae.remesh.subdivide import SemiRegularMesh, check_semiregular, subdivide

__all__ = ["CoarseningResult", "coarsen", "SemiRegularMesh", "check_semiregular", "subdivide"]
