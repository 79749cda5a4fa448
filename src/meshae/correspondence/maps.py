"""Point-to-point and functional maps between two meshes (§2.4.1-2.4.2, §4.4).

Conventions (read these first; pyFM names the same arrays differently)
----------------------------------------------------------------------
Subscripts follow the direction in which **functions** travel, for p2p maps and functional
maps alike, so that a p2p map and the functional map it induces carry the same name:

* ``C_ab`` maps functions on mesh ``a`` to functions on mesh ``b``: spectral coefficients
  ``x_a`` (``k_a``) of a function on ``a`` become ``C_ab @ x_a`` (``k_b``) on ``b``. Its shape is
  ``(k_b, k_a)``. This is the thesis' ``C_ij`` of eq. (2.10) (``C_ij Y_i ~ Y_j``) and its
  ``C_21 = Phi_1^dagger Pi_12^T Phi_2`` of §2.4.2 (functions on 2 to functions on 1).
* ``p2p_ab`` is an integer array of length ``n_b`` (one entry per vertex of ``b``) with values
  in ``0..n_a-1``: ``p2p_ab[j]`` is the vertex of ``a`` matched to vertex ``j`` of ``b``. It
  pulls functions from ``a`` back to ``b``: ``f_b = f_a[p2p_ab]``. It is the thesis' vertex map
  ``T_ba : M_b -> M_a`` with matrix ``Pi_ba`` (``n_a x n_b``), and
  ``C_ab = Phi_b^dagger Pi_ba^T Phi_a = Phi_b^T M_b Phi_a[p2p_ab]``.
* Functions taking ``basis_source, basis_target`` use ``a = source``, ``b = target``: the
  functional map goes source -> target (``(k_target, k_source)``) and the p2p map has one
  entry per *target* vertex, valued in the *source*.
* pyFM calls the same objects ``FM_12`` (our ``C_12``) and ``p2p_21`` (our ``p2p_12``:
  its ``get_p2p`` returns, for each vertex of mesh2, a vertex of mesh1).

Scale
-----
Functional maps and spectra depend on the meshes' scale (``C_ab`` scales with
``sqrt(area_b / area_a)``, eigenvalues with ``1 / area``). Every :class:`SpectralBasis` given
to this package is therefore rescaled to unit total mass on entry (:func:`normalize_basis`):
this is exactly the basis of the mesh scaled to unit area, and idempotent. Functional maps
returned here are expressed in those unit-area bases.

Contents: :func:`p2p_to_fmap`, :func:`fmap_to_p2p` (nearest neighbours in the aligned
spectral embeddings), :func:`descriptor_fmap` (eq. 2.9 / 4.1 with pyFM's energies, or the
closed-form least squares of eq. 4.1), :func:`zoomout` (ZoomOut refinement [MRR+19], on all
vertices or on :func:`farthest_point_sampling` samples), :func:`extrinsic_p2p`,
:func:`unsupervised_p2p_map` (descriptor or extrinsic map -> ZoomOut, the unsupervised maps
of §5.3.3) and :func:`geodesic_map_error`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from meshae.geometry.spectral import SpectralBasis, spectral_basis

__all__ = [
    "FmapWeights",
    "UnsupervisedMap",
    "normalize_basis",
    "unit_area_basis",
    "check_p2p",
    "p2p_to_fmap",
    "fmap_to_p2p",
    "nearest_neighbors",
    "descriptor_fmap",
    "farthest_point_sampling",
    "zoomout",
    "extrinsic_p2p",
    "deformation_refined_p2p",
    "unsupervised_p2p_map",
    "geodesic_map_error",
]

UNIT_MASS_RTOL = 1e-12  # a basis whose total mass is 1 within this is returned as is
KDTREE_MAX_DIM = 8  # nearest neighbours: cKDTree up to this embedding dimension, else brute force
DEGENERATE_FACE_RTOL = 1e-12  # faces below this fraction of the mean area are left out of pyFM's operators
BRUTE_CHUNK_BYTES = 64 * 2**20  # memory of one (queries x reference) block of the brute-force search


# --------------------------------------------------------------------------- bases and inputs


def normalize_basis(basis: SpectralBasis) -> SpectralBasis:
    """The basis of the same mesh scaled to unit area: ``Phi * sqrt(A)``, ``lambda * A``, ``M / A``.

    Exact for Laplacians whose stiffness is scale invariant (cotan, robust, ...), where scaling
    a mesh by ``s`` maps ``(lambda, phi, M)`` to ``(lambda / s^2, phi / s, s^2 M)``. Returns the
    input unchanged when its total mass is already 1.
    """
    if not isinstance(basis, SpectralBasis):
        raise TypeError(f"expected a SpectralBasis, got {type(basis).__name__}")
    area = float(np.sum(basis.mass))
    if not area > 0:
        raise ValueError(f"the basis has total mass {area}: cannot normalize to unit area")
    if abs(area - 1.0) <= UNIT_MASS_RTOL:
        return basis
    return SpectralBasis(evals=basis.evals * area, evecs=basis.evecs * np.sqrt(area), mass=basis.mass / area)


def _sizes(basis: SpectralBasis, k: int | None, name: str) -> int:
    k = basis.k if k is None else int(k)
    if not 1 <= k <= basis.k:
        raise ValueError(f"{name} must be in 1..{basis.k} (eigenpairs in the basis), got {k}")
    return k


def check_p2p(p2p: Any, n_rows: int, n_values: int, name: str = "p2p") -> np.ndarray:
    """Validate a p2p map: ``n_rows`` integer entries in ``0..n_values-1``; returns int64."""
    p2p = np.asarray(p2p)
    if p2p.ndim != 1 or p2p.shape[0] != n_rows:
        raise ValueError(
            f"{name} must have one entry per target vertex, shape ({n_rows},), got {p2p.shape} "
            "(convention: p2p[j] = source vertex matched to target vertex j)"
        )
    if not np.issubdtype(p2p.dtype, np.integer):
        raise ValueError(f"{name} must hold integer vertex indices, got dtype {p2p.dtype}")
    if p2p.size and (p2p.min() < 0 or p2p.max() >= n_values):
        raise IndexError(f"{name} has values outside 0..{n_values - 1} (the source mesh has {n_values} vertices)")
    return p2p.astype(np.int64, copy=False)


def _check_fmap(fmap: Any, basis_source: SpectralBasis, basis_target: SpectralBasis) -> np.ndarray:
    fmap = np.asarray(fmap, dtype=np.float64)
    if fmap.ndim != 2:
        raise ValueError(f"a functional map is a matrix (k_target, k_source), got shape {fmap.shape}")
    k_target, k_source = fmap.shape
    if k_source > basis_source.k or k_target > basis_target.k:
        raise ValueError(
            f"functional map of shape {fmap.shape} (k_target, k_source) needs {k_source} source and "
            f"{k_target} target eigenvectors; the bases have {basis_source.k} and {basis_target.k}"
        )
    return fmap


# --------------------------------------------------------------------------- p2p <-> fmap


def p2p_to_fmap(
    basis_source: SpectralBasis,
    basis_target: SpectralBasis,
    p2p: Any,
    k_source: int | None = None,
    k_target: int | None = None,
) -> np.ndarray:
    """Functional map ``C_st = Phi_t^dagger Pi_ts^T Phi_s`` (§2.4.2), shape ``(k_target, k_source)``.

    ``p2p[j]`` is the source vertex matched to target vertex ``j`` (length ``n_target``); with
    M-orthonormal bases ``Phi_t^dagger = Phi_t^T M_t`` (the mass-weighted pseudo-inverse), so
    ``C_st = Phi_t^T M_t Phi_s[p2p]``. In the thesis' names for source 2, target 1 this is
    ``C_21 = Phi_1^dagger Pi_12^T Phi_2``. ``k_source`` / ``k_target`` default to all eigenpairs.
    """
    basis_source, basis_target = normalize_basis(basis_source), normalize_basis(basis_target)
    k_source = _sizes(basis_source, k_source, "k_source")
    k_target = _sizes(basis_target, k_target, "k_target")
    p2p = check_p2p(p2p, basis_target.evecs.shape[0], basis_source.evecs.shape[0])
    pulled_back = basis_source.evecs[p2p, :k_source]  # (n_t, k_s): Pi_ts^T Phi_s
    return basis_target.evecs[:, :k_target].T @ (basis_target.mass[:, None] * pulled_back)


def nearest_neighbors(reference: np.ndarray, queries: np.ndarray, workers: int = 1) -> np.ndarray:
    """Index of the nearest row of ``reference`` for every row of ``queries`` (Euclidean).

    A ``scipy.spatial.cKDTree`` up to ``KDTREE_MAX_DIM`` dimensions; above, a chunked brute
    force (``|x|^2 - 2 x.y`` by matrix products, blocks of ``BRUTE_CHUNK_BYTES``). Measured on
    GALLOP embeddings (benchmarks/bench_correspondence.py): the kd-tree wins up to ~60
    dimensions *when the map is already good* (horse 8k x 8k, 30 dims: 0.08 s vs 0.3 s) but
    collapses when the embeddings are not aligned, i.e. in the first iterations of a map
    (camel 22k vs elephant 42k, 20 dims: 18 s vs 9 s; 40 dims: 59 s vs 6 s), so the
    predictable brute force is used above 8 dimensions (pyFM's threshold too).
    """
    reference = np.ascontiguousarray(reference, dtype=np.float64)
    queries = np.ascontiguousarray(queries, dtype=np.float64)
    if reference.ndim != 2 or queries.ndim != 2 or reference.shape[1] != queries.shape[1]:
        raise ValueError(f"embeddings must be (n, d) with one d, got {reference.shape} and {queries.shape}")
    if reference.shape[0] == 0:
        raise ValueError("no reference points to match against")
    if reference.shape[1] <= KDTREE_MAX_DIM:
        return cKDTree(reference).query(queries, k=1, workers=workers)[1].astype(np.int64)
    return _brute_nearest(reference, queries)


def _brute_nearest(reference: np.ndarray, queries: np.ndarray) -> np.ndarray:
    squared_norms = np.einsum("ij,ij->i", reference, reference)
    result = np.empty(queries.shape[0], dtype=np.int64)
    chunk = max(1, BRUTE_CHUNK_BYTES // (8 * reference.shape[0]))
    for start in range(0, queries.shape[0], chunk):
        block = queries[start : start + chunk]
        scores = block @ reference.T
        scores *= -2.0
        scores += squared_norms
        result[start : start + chunk] = np.argmin(scores, axis=1)
    return result


def fmap_to_p2p(
    fmap: Any, basis_source: SpectralBasis, basis_target: SpectralBasis, workers: int = 1
) -> np.ndarray:
    """p2p map (length ``n_target``, values in the source) from ``C_st`` (``(k_target, k_source)``).

    ``C_st = Phi_t^dagger Pi_ts^T Phi_s`` means ``Phi_t C_st ~ Pi_ts^T Phi_s`` restricted to the
    span, i.e. the delta at target vertex ``j`` and its source match have close coefficients:
    target vertex ``j`` is matched to the nearest row of ``Phi_s C_st^T`` (the source vertices'
    embeddings transported to the target basis) from row ``j`` of ``Phi_t`` [OBCS+12] (pyFM's
    default, ``use_adj=False``). Uses the first ``k_source`` / ``k_target`` eigenvectors.
    """
    basis_source, basis_target = normalize_basis(basis_source), normalize_basis(basis_target)
    fmap = _check_fmap(fmap, basis_source, basis_target)
    k_target, k_source = fmap.shape
    source_embedding = basis_source.evecs[:, :k_source] @ fmap.T  # (n_s, k_t)
    return nearest_neighbors(source_embedding, basis_target.evecs[:, :k_target], workers=workers)


# --------------------------------------------------------------------------- fmaps from descriptors


@dataclass(frozen=True)
class FmapWeights:
    """Weights of the functional-map energy (pyFM's ``fit``; only their ratios matter there).

    ``descr``: descriptor preservation ``||C A_s - A_t||^2`` (eq. 2.9); ``lap``: Laplacian
    commutativity ``||C Lambda_s - Lambda_t C||^2`` (eq. 4.1, [OBCS+12]); ``dcomm``: descriptor
    commutativity [NO17]; ``orient``: orientation preservation [RPWO18]. The defaults are
    pyFM's, plus ``orient=1``: on the GALLOP horse it resolves the left/right symmetry that the
    intrinsic energies cannot (frame 0 -> 20 after ZoomOut: geodesic error 0.035 without,
    0.011 with it; benchmarks/bench_correspondence.py).
    """

    descr: float = 1e-1
    lap: float = 1e-3
    dcomm: float = 1.0
    orient: float = 1.0

    def __post_init__(self) -> None:
        values = (self.descr, self.lap, self.dcomm, self.orient)
        if any(value < 0 for value in values) or sum(values) <= 0:
            raise ValueError(f"energy weights must be >= 0 and not all zero, got {values}")


def _descriptor_coefficients(basis: SpectralBasis, descriptors: np.ndarray, k: int) -> np.ndarray:
    """``Phi^dagger F`` (k, p) of area-L2-normalized descriptor columns."""
    norms = np.sqrt(np.einsum("n,np,np->p", basis.mass, descriptors, descriptors))
    if np.any(norms <= 0):
        raise ValueError("a descriptor column is zero on the whole mesh")
    return basis.evecs[:, :k].T @ (basis.mass[:, None] * (descriptors / norms))


def _closed_form_fmap(
    basis_source: SpectralBasis, basis_target: SpectralBasis, descr_source: np.ndarray,
    descr_target: np.ndarray, k: int, weight_lap: float,
) -> np.ndarray:
    """``argmin_C ||C A_s - A_t||^2 + w ||C Lambda_s - Lambda_t C||^2`` (eq. 4.1), row by row.

    The Laplacian term is diagonal in the entries (``(mu_c - lambda_r) c_rc``), so row ``r``
    solves ``c_r (A_s A_s^T + w diag((mu - lambda_r)^2)) = a_t,r A_s^T``: one batched solve.
    """
    a_source = _descriptor_coefficients(basis_source, descr_source, k)  # (k, p)
    a_target = _descriptor_coefficients(basis_target, descr_target, k)
    gram = a_source @ a_source.T  # (k, k)
    penalty = np.square(basis_source.evals[None, :k] - basis_target.evals[:k, None])  # (r, c)
    systems = gram[None] + weight_lap * penalty[:, :, None] * np.eye(k)[None]  # (r, k, k)
    rhs = a_target @ a_source.T  # (r, k)
    return np.linalg.solve(systems, rhs[:, :, None])[:, :, 0]  # systems are symmetric


def _nondegenerate_faces(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Faces of non-zero area: pyFM's orientation operator divides by face normals and areas,
    and one zero-area face (1,296 in the GALLOP camel) turns the whole energy into NaN."""
    from meshae.geometry.mesh import face_areas

    areas = face_areas(vertices, faces)
    keep = areas > DEGENERATE_FACE_RTOL * areas.mean()
    if not keep.any():
        raise ValueError("all faces have zero area")
    return faces[keep]


def _pyfm_mesh(basis: SpectralBasis, mesh: tuple[np.ndarray, np.ndarray] | None):
    """A pyFM TriMesh carrying our (unit-area) eigenpairs instead of its own."""
    from pyFM.mesh import TriMesh

    n = basis.evecs.shape[0]
    if mesh is None:  # descriptor / Laplacian energies read only the basis: a placeholder cloud
        trimesh = TriMesh(np.zeros((n, 3)))
    else:
        vertices, faces = mesh
        vertices = np.asarray(vertices, dtype=np.float64)
        if vertices.shape != (n, 3):
            raise ValueError(f"mesh has vertices of shape {vertices.shape}, the basis has {n} vertices")
        trimesh = TriMesh(vertices, _nondegenerate_faces(vertices, np.asarray(faces, dtype=np.int64)))
    trimesh.mass = sp.diags(basis.mass).tocsc()
    trimesh.eigenvalues = basis.evals.copy()
    trimesh.eigenvectors = basis.evecs.copy()
    return trimesh


def descriptor_fmap(
    basis_source: SpectralBasis,
    basis_target: SpectralBasis,
    descr_source: Any,
    descr_target: Any,
    k: int = 30,
    *,
    weights: FmapWeights = FmapWeights(),
    method: str = "pyfm",
    meshes: tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]] | None = None,
) -> np.ndarray:
    """Functional map ``C_st`` (``(k, k)``, source -> target) from vertex descriptors (§2.4.2, §4.4).

    ``descr_source`` ``(n_s, p)`` and ``descr_target`` ``(n_t, p)`` are corresponding descriptor
    functions (e.g. WKS columns), L2-normalized in the area inner product before projection.

    * ``method="pyfm"``: pyFM's ``FunctionalMapping.fit`` (L-BFGS) on our eigenpairs with the
      energies of :class:`FmapWeights`: eq. (2.9) + the Laplacian commutativity of eq. (4.1)
      (pyFM's resolvent form) + descriptor commutativity + orientation. The orientation term
      (``weights.orient > 0``) needs the triangles: ``meshes=((V_s, F_s), (V_t, F_t))``, with
      vertices at the scale of the bases (unit area).
    * ``method="closed_form"``: eq. (4.1) exactly, ``||C A_s - A_t||^2 + w_lap ||C Lambda_s -
      Lambda_t C||^2`` with the plain eigenvalue differences, solved in closed form
      (:func:`_closed_form_fmap`); ``weights.lap`` is ``w_lap``, the other weights are ignored.
    """
    basis_source, basis_target = normalize_basis(basis_source), normalize_basis(basis_target)
    k = int(k)
    if not 1 <= k <= min(basis_source.k, basis_target.k):
        raise ValueError(f"k must be in 1..{min(basis_source.k, basis_target.k)} (eigenpairs of both bases), got {k}")
    descr_source = _check_descriptors(descr_source, basis_source.evecs.shape[0], "descr_source")
    descr_target = _check_descriptors(descr_target, basis_target.evecs.shape[0], "descr_target")
    if descr_source.shape[1] != descr_target.shape[1]:
        raise ValueError(f"descriptors differ in number: {descr_source.shape[1]} vs {descr_target.shape[1]}")
    if method == "closed_form":
        return _closed_form_fmap(basis_source, basis_target, descr_source, descr_target, k, weights.lap)
    if method != "pyfm":
        raise ValueError(f"unknown method {method!r}: use 'pyfm' or 'closed_form'")
    if weights.orient > 0 and meshes is None:
        raise ValueError("the orientation term needs the meshes: pass meshes=((V_s, F_s), (V_t, F_t)) or orient=0")
    from pyFM.functional import FunctionalMapping

    mesh_source, mesh_target = (None, None) if meshes is None else meshes
    model = FunctionalMapping(_pyfm_mesh(basis_source, mesh_source), _pyfm_mesh(basis_target, mesh_target))
    model.preprocess(descr_type=None, k_process=min(basis_source.k, basis_target.k), k_descr=1)
    model.add_descriptors(descr_source, descr_target, normalize=True)
    model.fit(K=(k, k), w_descr=weights.descr, w_lap=weights.lap, w_dcomm=weights.dcomm, w_orient=weights.orient)
    fmap = np.asarray(model.FM_12, dtype=np.float64)  # pyFM's FM_12 is our C_12: (k2, k1)
    if not np.isfinite(fmap).all():
        raise FloatingPointError("pyFM's functional map optimization returned NaN or infinite entries")
    return fmap


def _check_descriptors(descriptors: Any, n: int, name: str) -> np.ndarray:
    descriptors = np.asarray(descriptors, dtype=np.float64)
    if descriptors.ndim == 1:
        descriptors = descriptors[:, None]
    if descriptors.ndim != 2 or descriptors.shape[0] != n or descriptors.shape[1] == 0:
        raise ValueError(f"{name} must be (n_vertices={n}, p >= 1), got {descriptors.shape}")
    if not np.isfinite(descriptors).all():
        raise ValueError(f"{name} has NaN or infinite values")
    return descriptors


# --------------------------------------------------------------------------- ZoomOut


def farthest_point_sampling(points: Any, n_samples: int, seed: int = 0) -> np.ndarray:
    """``n_samples`` indices of ``points`` (``(n, d)``) by Euclidean farthest point sampling.

    Starts from a seeded random point and adds the point farthest from those chosen; sorted
    indices. All points when ``n_samples >= n``.
    """
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[0] == 0:
        raise ValueError(f"points must be a non-empty (n, d) array, got shape {points.shape}")
    if n_samples < 1:
        raise ValueError(f"n_samples must be >= 1, got {n_samples}")
    if n_samples >= points.shape[0]:
        return np.arange(points.shape[0])
    chosen = np.empty(n_samples, dtype=np.int64)
    chosen[0] = np.random.default_rng(seed).integers(points.shape[0])
    distance = np.einsum("ij,ij->i", points - points[chosen[0]], points - points[chosen[0]])
    for index in range(1, n_samples):  # one O(n) update per sample: inherent to FPS
        chosen[index] = np.argmax(distance)
        offset = points - points[chosen[index]]
        np.minimum(distance, np.einsum("ij,ij->i", offset, offset), out=distance)
    return np.sort(chosen)


def zoomout(
    fmap: Any,
    basis_source: SpectralBasis,
    basis_target: SpectralBasis,
    k_final: int,
    step: int = 1,
    samples: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """ZoomOut refinement [MRR+19] of ``C_st`` (``(k_t, k_s)``) to ``(k_final, k_final)`` (§4.4).

    Alternates ``p2p = fmap_to_p2p(C)`` and ``C = p2p_to_fmap(p2p)`` one size larger, growing
    both sizes by ``step`` per iteration until ``k_final`` (the last step may be shorter).

    Our own loop rather than pyFM's ``zoomout_refine``: it runs on :class:`SpectralBasis`
    directly (no TriMesh), and takes any vertex samples. On all vertices both give the same map
    to the last bit; pyFM's is ~20 % faster there (horse, 30 -> 100 step 5: 4.4 s vs 5.3 s;
    sklearn's fused brute-force search), which does not matter on the default subsampled path
    (0.3 s; benchmarks/bench_correspondence.py).

    ``samples = (source_indices, target_indices)`` (e.g. :func:`farthest_point_sampling`) runs
    the iterations on those vertices only, as [MRR+19] do for large meshes: the p2p map between
    the samples and ``C`` by least squares ``Phi_t[samples_t] C ~ Phi_s[p2p]`` (no mass matrix
    on a subsample).
    """
    basis_source, basis_target = normalize_basis(basis_source), normalize_basis(basis_target)
    fmap = _check_fmap(fmap, basis_source, basis_target)
    k_final, step = int(k_final), int(step)
    if step < 1:
        raise ValueError(f"step must be >= 1, got {step}")
    if k_final < max(fmap.shape) or k_final > min(basis_source.k, basis_target.k):
        raise ValueError(
            f"k_final must be in {max(fmap.shape)}..{min(basis_source.k, basis_target.k)} "
            f"(the map's size .. eigenpairs of both bases), got {k_final}"
        )
    if samples is None:
        phi_source = phi_target = None
    else:
        phi_source = basis_source.evecs[_sample_indices(samples[0], basis_source, "source")]
        phi_target = basis_target.evecs[_sample_indices(samples[1], basis_target, "target")]
    k_target, k_source = fmap.shape
    while (k_target, k_source) != (k_final, k_final):
        new_target, new_source = min(k_target + step, k_final), min(k_source + step, k_final)
        if samples is None:
            p2p = fmap_to_p2p(fmap, basis_source, basis_target)
            fmap = p2p_to_fmap(basis_source, basis_target, p2p, k_source=new_source, k_target=new_target)
        else:
            p2p = nearest_neighbors(phi_source[:, :k_source] @ fmap.T, phi_target[:, :k_target])
            fmap = np.linalg.lstsq(phi_target[:, :new_target], phi_source[p2p, :new_source], rcond=None)[0]
        k_target, k_source = new_target, new_source
    return fmap


def _sample_indices(indices: Any, basis: SpectralBasis, name: str) -> np.ndarray:
    indices = np.asarray(indices)
    n = basis.evecs.shape[0]
    if indices.ndim != 1 or indices.size == 0 or not np.issubdtype(indices.dtype, np.integer):
        raise ValueError(
            f"{name} samples must be a non-empty 1-D integer index array, got {indices.shape} {indices.dtype}"
        )
    if indices.min() < 0 or indices.max() >= n:
        raise IndexError(f"{name} samples out of range 0..{n - 1}")
    return indices


# --------------------------------------------------------------------------- deformation refinement


def deformation_refined_p2p(
    p2p: Any,
    fmap: Any,
    vertices_source: Any,
    vertices_target: Any,
    basis_source: SpectralBasis,
    basis_target: SpectralBasis,
    k_smooth: int = 50,
    weight: float = 1.0,
    iterations: int = 1,
) -> np.ndarray:
    """Refine ``p2p_st`` by nearest neighbours in spectral coordinates *and* positions of the
    target deformed by the map's own smooth displacement.

    A spectral nearest-neighbour step (:func:`fmap_to_p2p`, ZoomOut's last one) matches each
    target vertex to the source vertex of closest transported eigenfunction values; where
    eigenfunctions of close eigenvalues mix, nearby but wrong vertices tie. Positions break the
    tie once the target is moved onto the source: the displacement ``V_s[p2p] - V_t`` of the
    current map, projected onto the target's first ``k_smooth`` eigenfunctions (a spectral
    low-pass, ``Phi Phi^T M d``), keeps the pose change and drops the map's local errors. Each
    iteration then matches the rows ``[Phi_t, w (V_t + d_smooth)]`` to ``[Phi_s C_st^T, w V_s]``,
    with ``w = weight * median spectral offset / median residual position offset`` of the current
    matches, so that both parts count alike at ``weight = 1``.

    This is one step of the product-space alignment of Smooth Shells [ELC20] (Eisenberger,
    Lähner, Cremers, CVPR 2020: spectral and Cartesian coordinates, a deformation in the low
    eigenfunctions) without its coarse-to-fine schedule, which measured worse here (10 -> 25 -> 50
    eigenfunctions: 2.67 against one step's 2.18, benchmarks/bench_deformation_schedule.py);
    pyFM's refinements (ICP, ZoomOut) are purely spectral, hence by hand. Vertex positions must be
    posed alike and normalized alike (:func:`unit_area_basis`), as in :func:`unsupervised_p2p_map`.

    Measured on the GALLOP horse: frame 0 -> 20 after ZoomOut to k = 100, mean geodesic error
    0.0116 -> 0.0073 (of sqrt(area)); three test frames mapped to their template, RecErr of the
    targets Pi V 4.33 -> 2.18 after ZoomOut to k = 100 and 2.69 -> 1.95 after k = 300
    (``k_smooth`` 50; ``weight`` 0.5 / 1 / 2 / 3: 2.27 / 1.95 / 2.04 / 2.20; ``k_smooth`` 20 / 100:
    2.33 / 2.43; three iterations at weight 2: 2.42, the error compounds;
    benchmarks/bench_map_target_floor.py); the unsupervised CCLB-AE trained on such maps
    (Table 8.8, 48 epochs) ends at 2.81 / 2.68 / 2.42 against 3.28 / 3.34 / 3.28 (seeds 0-2). A map
    that is exact between identical meshes stays exact (zero displacement, zero offsets).

    Returns the refined ``p2p_st`` (``(n_t,)``, values in the source).
    """
    basis_source, basis_target = normalize_basis(basis_source), normalize_basis(basis_target)
    fmap = _check_fmap(fmap, basis_source, basis_target)
    source = _check_vertices(vertices_source, basis_source, "vertices_source")
    target = _check_vertices(vertices_target, basis_target, "vertices_target")
    p2p = check_p2p(p2p, target.shape[0], source.shape[0])
    if not 1 <= k_smooth <= basis_target.k:
        raise ValueError(f"k_smooth must be in 1..{basis_target.k} (the target's eigenpairs), got {k_smooth}")
    if weight <= 0 or iterations < 1:
        raise ValueError(f"need weight > 0 and iterations >= 1, got weight={weight}, iterations={iterations}")
    k_target, k_source = fmap.shape
    spectral_source = basis_source.evecs[:, :k_source] @ fmap.T
    spectral_target = basis_target.evecs[:, :k_target]
    low = basis_target.evecs[:, :k_smooth]
    for _ in range(iterations):
        deformed = target + low @ (low.T @ (basis_target.mass[:, None] * (source[p2p] - target)))
        scale = weight * _position_weight(spectral_source[p2p] - spectral_target, source[p2p] - deformed)
        p2p = nearest_neighbors(np.hstack([spectral_source, scale * source]),
                                np.hstack([spectral_target, scale * deformed]))
    return p2p


def _position_weight(spectral_offsets: np.ndarray, position_offsets: np.ndarray) -> float:
    """``median |spectral offset| / median |position offset|``; 1 where either vanishes (an
    exact map: any weight keeps it)."""
    spectral = float(np.median(np.linalg.norm(spectral_offsets, axis=1)))
    position = float(np.median(np.linalg.norm(position_offsets, axis=1)))
    return spectral / position if spectral > 0 and position > 0 else 1.0


def _check_vertices(vertices: Any, basis: SpectralBasis, name: str) -> np.ndarray:
    vertices = np.asarray(vertices, dtype=np.float64)
    if vertices.shape != (basis.evecs.shape[0], 3):
        raise ValueError(f"{name} must be ({basis.evecs.shape[0]}, 3) like its basis, got {vertices.shape}")
    return vertices


# --------------------------------------------------------------------------- the pipeline


def extrinsic_p2p(vertices_source: Any, vertices_target: Any) -> np.ndarray:
    """p2p map (length ``n_target``, values in the source) by nearest vertex positions.

    Meaningful only for meshes posed in one frame and normalized alike (unit area, centred:
    :func:`meshae.geometry.normalize.normalize_unit_area`); no rigid alignment is attempted.
    """
    source = np.asarray(vertices_source, dtype=np.float64)
    return nearest_neighbors(source, np.asarray(vertices_target, dtype=np.float64))


@dataclass(frozen=True)
class UnsupervisedMap:
    """Result of :func:`unsupervised_p2p_map` (source = mesh 1, target = mesh 2).

    Attributes:
        p2p: ``p2p_12`` (``(n_2,)``): ``p2p[j]`` is the vertex of mesh 1 matched to vertex ``j`` of
            mesh 2 (pyFM's ``p2p_21``).
        fmap: ``C_12`` (``(k_final, k_final)``), functions on mesh 1 to mesh 2, in the bases below.
        basis_source, basis_target: the unit-area bases (``k_final`` eigenpairs) of the two meshes.
        fmap_init: the initial map before ZoomOut (``(k_init, k_init)``).
    """

    p2p: np.ndarray
    fmap: np.ndarray
    basis_source: SpectralBasis
    basis_target: SpectralBasis
    fmap_init: np.ndarray


def unit_area_basis(vertices: Any, faces: Any, k: int, kind: str = "robust", cache: bool = True):
    """``(normalized vertices, basis)``: the mesh at unit area, centred, and its ``k`` eigenpairs —
    what :func:`unsupervised_p2p_map` matches in (disk-cached by content)."""
    from meshae.geometry.normalize import normalize_unit_area

    normalized, _ = normalize_unit_area(np.asarray(vertices, dtype=np.float64), np.asarray(faces))
    return normalized, normalize_basis(spectral_basis(normalized, faces, k, kind=kind, cache=cache))


def _descriptors(basis: SpectralBasis, kind: str, n_descr: int, descr_step: int) -> np.ndarray:
    from meshae.geometry.descriptors import hks, wks

    if kind == "wks":
        values = wks(basis, n_energies=n_descr)
    elif kind == "hks":
        values = hks(basis, n_times=n_descr)
    else:
        raise ValueError(f"unknown descriptors {kind!r}: use 'wks' or 'hks'")
    return values[:, ::descr_step]


def unsupervised_p2p_map(
    V1: Any,
    F1: Any,
    V2: Any,
    F2: Any,
    k_init: int = 30,
    k_final: int = 100,
    descriptors: str = "wks",
    n_descr: int = 100,
    descr_step: int = 5,
    zoomout_step: int = 5,
    zoomout_samples: int | None = 2000,
    weights: FmapWeights = FmapWeights(),
    init: str = "descriptors",
    refine: bool = True,
    deform_k: int | None = None,
    deform_weight: float = 1.0,
    deform_iterations: int = 1,
    sample_seed: int = 0,
    xyz_descriptors: int = 0,
    reverse_zoomout: bool = False,
    kind: str = "robust",
    cache: bool = True,
) -> UnsupervisedMap:
    """Unsupervised p2p map between two meshes: initial functional map -> ZoomOut (§4.4, §5.3.3).

    Both meshes are normalized to unit area (and centred) first and get ``k_final`` eigenpairs
    (:func:`spectral_basis`, ``kind``). The ``(k_init, k_init)`` initial map comes from

    * ``init="descriptors"`` (default, intrinsic): ``n_descr`` WKS (or HKS) descriptors, every
      ``descr_step``-th kept, and :func:`descriptor_fmap` (pyFM's energies with ``weights``),
      with the three normalized vertex coordinates appended ``xyz_descriptors`` times (see below);
    * ``init="extrinsic"``: nearest neighbours between the normalized vertex positions
      (:func:`extrinsic_p2p`), for shapes posed in one coordinate frame, as GALLOP's animals are.
      Between *different* animals the descriptor map fails (horse -> elephant: front/back
      and left/right agree for about half the vertices, i.e. chance; benchmark), the
      extrinsic one does not.

    then (``refine=True``) ZoomOut to ``k_final`` in steps of ``zoomout_step`` on
    ``zoomout_samples`` farthest-point samples of each mesh (``None``: on all vertices) and the
    final p2p map on all vertices. With ``refine=False`` the initial p2p map is returned as is,
    with its ``(k_final, k_final)`` functional map: ZoomOut assumes near-isometric shapes and
    between different GALLOP animals it degrades the extrinsic map (the benchmark's Fig. 2.6
    table: CCLB reconstruction errors at k2 = 50 of 0.07-0.09 unrefined, 0.10-0.15 refined).

    Subsampled ZoomOut is as accurate here and far faster: horse frame 0 -> 20, geodesic error
    0.012-0.015 with 1,000-3,000 samples against 0.0135 on all vertices, 0.5 s against 7 s of
    ZoomOut; camel -> elephant on all vertices takes 215 s (benchmarks/bench_correspondence.py).
    The samples start from a random vertex drawn with ``sample_seed`` (:func:`farthest_point_sampling`);
    the map's error depends on it (three horse test frames' targets 4.33 / 4.61 / 4.63 for seeds
    0 / 1 / 2, one frame's by up to 40 %), so a second seed tells a setting's gain from luck.

    ``xyz_descriptors`` (default 0) appends copies of the unit-area, centred x, y, z columns to
    the descriptors, each copy weighing as much as one WKS column in the descriptor and
    commutativity energies: for collections posed in one coordinate frame (GALLOP's frames), a
    signal that tells the legs apart, which WKS and the orientation term cannot. On the GALLOP
    camel the intrinsic maps swap legs on most frames (geodesic error 0.151 over the 48 frames,
    the horse's 0.013; frames 20 / 30 / 40 / 8: 0.156 / 0.214 / 0.075 / 0.15, the wrong vertices
    on the legs), and 5 copies bring them to 0.018 / 0.020 / 0.020 / 0.021 — the floor of the
    spectral recovery itself (the true map at 100 eigenvectors: 0.016-0.018); 1 copy fixes two
    of the four. The learned maps of the thesis see the coordinates too (DISCO-AE's stage 1 is a
    DiffusionNet on xyz).

    ``reverse_zoomout`` (default ``False``) runs the ZoomOut from mesh 2 to mesh 1, started from
    the transposed initial map, and transposes its result back (for M-orthonormal bases of two
    near-isometric unit-area meshes ``C_21 ≈ C_12^T``). ZoomOut is not symmetric: its p2p step
    gives every vertex of the *target* mesh its nearest source vertex in the spectral embedding.
    On the GALLOP camel with the coordinates among the descriptors, frames 4 / 5 / 8 / 17 / 18 to
    the template stay at a geodesic error of 0.08 (0.057 on frame 8) however many samples (2,000 /
    6,000) or whichever seed, from equally good initial maps (0.12 both ways); the template -> frame
    ZoomOut reaches 0.020 on them (frame 4: 0.0203 transposed, 0.0198 in its own direction), and
    all 48 frames 0.018 (max 0.026; ``cclb_maps``' report of ``cclb_ae_unsupervised_xyz_reverse_maps``)
    against the forward ZoomOut's 0.030 (max 0.083). On the horse's default maps (no coordinates)
    it makes no difference: 48 frames 0.0137 against 0.0132 (frames 20 and 44: 0.0117 / 0.0137).

    ``deform_k`` (default ``None``: off) finishes with :func:`deformation_refined_p2p`
    (``k_smooth=deform_k``, ``weight=deform_weight``, ``iterations=deform_iterations``) on the
    normalized vertices, and the returned ``C_12`` is that p2p map's.

    Returns ``p2p_12`` (one entry per vertex of mesh 2, valued in mesh 1) and ``C_12`` (functions
    on mesh 1 -> mesh 2); see :class:`UnsupervisedMap`.
    """
    if not 1 <= k_init <= k_final:
        raise ValueError(f"need 1 <= k_init <= k_final, got k_init={k_init}, k_final={k_final}")
    if n_descr < 1 or descr_step < 1:
        raise ValueError(f"n_descr and descr_step must be >= 1, got {n_descr} and {descr_step}")
    if xyz_descriptors < 0 or (xyz_descriptors and init != "descriptors"):
        raise ValueError(f"xyz_descriptors must be >= 0 and needs init='descriptors', got {xyz_descriptors} with init={init!r}")
    if init not in ("descriptors", "extrinsic"):
        raise ValueError(f"unknown init {init!r}: use 'descriptors' or 'extrinsic'")
    if reverse_zoomout and not refine:
        raise ValueError("reverse_zoomout needs refine=True (it reverses the ZoomOut refinement)")
    V1n, basis_1 = unit_area_basis(V1, F1, k_final, kind, cache)
    V2n, basis_2 = unit_area_basis(V2, F2, k_final, kind, cache)
    if init == "extrinsic":
        p2p_init = extrinsic_p2p(V1n, V2n)
        fmap_init = p2p_to_fmap(basis_1, basis_2, p2p_init, k_source=k_init, k_target=k_init)
    else:
        descr_1 = np.hstack([_descriptors(basis_1, descriptors, n_descr, descr_step)] + [V1n] * xyz_descriptors)
        descr_2 = np.hstack([_descriptors(basis_2, descriptors, n_descr, descr_step)] + [V2n] * xyz_descriptors)
        meshes = ((V1n, np.asarray(F1)), (V2n, np.asarray(F2))) if weights.orient > 0 else None
        fmap_init = descriptor_fmap(basis_1, basis_2, descr_1, descr_2, k=k_init, weights=weights, meshes=meshes)
        p2p_init = None
    if not refine:
        p2p = fmap_to_p2p(fmap_init, basis_1, basis_2) if p2p_init is None else p2p_init
        fmap = p2p_to_fmap(basis_1, basis_2, p2p)
    else:
        samples = None
        if zoomout_samples is not None:
            samples = (farthest_point_sampling(V1n, zoomout_samples, seed=sample_seed),
                       farthest_point_sampling(V2n, zoomout_samples, seed=sample_seed))
        if reverse_zoomout:
            fmap = zoomout(fmap_init.T, basis_2, basis_1, k_final, step=zoomout_step,
                           samples=None if samples is None else samples[::-1]).T
        else:
            fmap = zoomout(fmap_init, basis_1, basis_2, k_final, step=zoomout_step, samples=samples)
        p2p = fmap_to_p2p(fmap, basis_1, basis_2)
    if deform_k is not None:
        p2p = deformation_refined_p2p(p2p, fmap, V1n, V2n, basis_1, basis_2, k_smooth=deform_k,
                                      weight=deform_weight, iterations=deform_iterations)
        fmap = p2p_to_fmap(basis_1, basis_2, p2p)
    return UnsupervisedMap(p2p=p2p, fmap=fmap, basis_source=basis_1, basis_target=basis_2, fmap_init=fmap_init)


# --------------------------------------------------------------------------- evaluation


def geodesic_map_error(
    V: Any, F: Any, p2p_pred: Any, p2p_true: Any, n_samples: int | None = 1000, seed: int = 0
) -> float:
    """Mean geodesic distance between predicted and true matches, divided by ``sqrt(area)``.

    ``V, F`` is the mesh the maps point *into* (the source: ``p2p[j]`` are its vertices); both
    maps have one entry per target vertex. ``n_samples`` target vertices are drawn without
    replacement (``seed``; ``None``: all) and for each the heat-method geodesic distance
    (:class:`meshae.geometry.geodesics.GeodesicSolver`, one solve per distinct true match) from
    ``p2p_true[j]`` to ``p2p_pred[j]`` is measured; equal matches count exactly 0.
    """
    from meshae.geometry.geodesics import GeodesicSolver
    from meshae.geometry.metrics import vertex_areas

    V = np.asarray(V, dtype=np.float64)
    p2p_true = check_p2p(p2p_true, np.asarray(p2p_true).shape[0], V.shape[0], "p2p_true")
    p2p_pred = check_p2p(p2p_pred, p2p_true.shape[0], V.shape[0], "p2p_pred")
    rows = np.arange(p2p_true.shape[0])
    if n_samples is not None:
        if n_samples < 1:
            raise ValueError(f"n_samples must be >= 1 or None, got {n_samples}")
        if n_samples < rows.size:
            rows = np.sort(np.random.default_rng(seed).choice(rows.size, n_samples, replace=False))
    true, pred = p2p_true[rows], p2p_pred[rows]
    errors = np.zeros(rows.size)
    wrong = true != pred
    if wrong.any():
        solver = GeodesicSolver(V, F)
        sources, inverse = np.unique(true[wrong], return_inverse=True)
        wrong_rows, wrong_pred = np.flatnonzero(wrong), pred[wrong]
        order = np.argsort(inverse, kind="stable")  # the rows of each source, source by source
        bounds = np.searchsorted(inverse[order], np.arange(sources.size + 1))
        for index, source in enumerate(sources.tolist()):  # one heat solve per distinct source
            members = order[bounds[index] : bounds[index + 1]]
            errors[wrong_rows[members]] = solver.distance(source)[wrong_pred[members]]
    if not np.isfinite(errors).all():
        raise ValueError("some predicted matches lie in another connected component than the true ones")
    return float(errors.mean() / np.sqrt(vertex_areas(V, F).sum()))
