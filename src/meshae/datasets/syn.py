"""SYN: regularly meshed triangles whose three corners are bent up and down (§7.1.4).

**Mesh.** One equilateral triangle of side length 1 in the ``z = 0`` plane, corners
``P0 = (0, 0)``, ``P1 = (1, 0)``, ``P2 = (1/2, sqrt(3)/2)``, refined regularly ``N = 16`` times
along every edge (refinement level 4, as a semi-regular patch of §5.2): ``(N+1)(N+2)/2 = 153``
vertices and ``N^2 = 256`` triangles. Vertex ``(i, j)``, ``i + j <= N``, has barycentric
coordinates ``b = ((N-i-j)/N, i/N, j/N)`` with respect to ``(P0, P1, P2)``; vertices are numbered
row by row (``j`` outer, ``i`` inner). Faces are counter-clockwise seen from ``+z``:
"up" triangles ``(i,j) (i+1,j) (i,j+1)`` then "down" triangles ``(i+1,j) (i+1,j+1) (i,j+1)``.

**Bending (our choice; the thesis gives no formula).** Corner ``k`` is folded up
(``p_k > 0``) or down (``p_k < 0``) by its parameter ``p_k`` (``alpha`` for ``P0``, ``beta``
for ``P1``, ``gamma`` for ``P2``), like bending the tip of a sheet of paper: the region beyond
the fold line ``b_k = fold_at`` (default 0.5, parallel to the opposite edge; the three regions
are disjoint because at most one barycentric coordinate exceeds 1/2) is rolled onto a cylinder
of curvature ``kappa_k = p_k * max_bend_angle / L`` with ``L = (1 - fold_at) * H`` the depth of
the region and ``H = sqrt(3)/2`` the triangle's height. A point at depth ``s = (b_k - fold_at) H``
beyond the fold line moves to::

    xy' = xy - s u_k + sin(kappa s) / kappa * u_k,     z' = (1 - cos(kappa s)) / kappa

(``u_k``: in-plane unit vector towards corner ``k``), so the tip turns by ``p_k *
max_bend_angle`` (default 90 degrees at ``|p_k| = 1``). The map is an isometry — edge lengths
are kept exactly, as for a bent sheet — and it is *nonlinear* in ``(alpha, beta, gamma)``:
the shapes lie on a curved three-parameter manifold, close to two-dimensional because of
eq. (7.1), which a linear model (PCA) cannot represent exactly with three components.

**Parameters (eq. 7.1).** ``(alpha, beta)`` run over a ``25 x 25`` grid of equally spaced values
in ``[-1, 1]^2`` (``alpha`` outer, ``beta`` inner), and
``gamma = 0.8 alpha - 0.5 beta + N(0, 0.15^2)`` with ``numpy.random.default_rng(seed)``.
``gamma`` is **not clipped** by default: eq. (7.1) itself reaches ``|0.8 alpha - 0.5 beta| = 1.3``
at the grid corners, so the thesis' "alpha, beta, gamma in [-1, 1]" cannot hold exactly for
the plane it samples from; clipping would bend that plane. ``clip_gamma=True`` clips to
``[-1, 1]`` for whoever wants the stated range instead.

**Split.** ``round(0.09 * 625) = 56`` triangles drawn without replacement by the same generator
(after the noise) are test, 569 train.
"""

from __future__ import annotations

import numpy as np

from meshae.datasets.contract import MeshSequence

SYN_SUBDIVISIONS = 16


def triangle_grid(subdivisions: int = SYN_SUBDIVISIONS) -> tuple[np.ndarray, np.ndarray]:
    """Barycentric coordinates ``(n, 3)`` and faces ``(N^2, 3)`` of a regularly refined triangle."""
    n = subdivisions
    jj, ii = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    keep = (ii + jj) <= n
    i, j = ii[keep], jj[keep]  # row by row: j outer, i inner
    index = -np.ones((n + 1, n + 1), dtype=np.int64)
    index[i, j] = np.arange(len(i))
    bary = np.stack([n - i - j, i, j], axis=1) / n

    ui, uj = i[(i + j) <= n - 1], j[(i + j) <= n - 1]
    up = np.stack([index[ui, uj], index[ui + 1, uj], index[ui, uj + 1]], axis=1)
    di, dj = i[(i + j) <= n - 2], j[(i + j) <= n - 2]
    down = np.stack([index[di + 1, dj], index[di + 1, dj + 1], index[di, dj + 1]], axis=1)
    return bary, np.concatenate([up, down]).astype(np.int64)


TRIANGLE_CORNERS = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, np.sqrt(3.0) / 2.0]])


def bend_triangle(
    params: np.ndarray, bary: np.ndarray, max_bend_angle: float = np.pi / 2, fold_at: float = 0.5
) -> np.ndarray:
    """Vertex positions ``(S, n, 3)`` of triangles folded by ``params (S, 3)`` (module docstring)."""
    if not 1.0 / 3.0 <= fold_at < 1.0:
        raise ValueError(f"fold_at must lie in [1/3, 1) so that the corner regions are disjoint, got {fold_at}")
    params = np.atleast_2d(np.asarray(params, dtype=np.float64))
    height = np.sqrt(3.0) / 2.0
    xy = bary @ TRIANGLE_CORNERS
    # u_k: unit vector from the edge opposite corner k towards corner k.
    opposite_mid = (TRIANGLE_CORNERS.sum(0) - TRIANGLE_CORNERS) / 2.0
    towards = (TRIANGLE_CORNERS - opposite_mid) / height  # (3, 2)
    depth = np.clip(bary - fold_at, 0.0, None) * height  # (n, 3): s per corner region
    kappa = params * max_bend_angle / ((1.0 - fold_at) * height)  # (S, 3)
    angle = kappa[:, None, :] * depth[None]  # (S, n, 3)
    # sin(k s)/k and (1 - cos(k s))/k written with sinc so that k -> 0 is exact (no division).
    along = depth[None] * np.sinc(angle / np.pi)
    lift = depth[None] * np.sin(angle / 2.0) * np.sinc(angle / (2.0 * np.pi))
    out = np.empty((params.shape[0], bary.shape[0], 3))
    out[..., :2] = xy + (along - depth[None]) @ towards
    out[..., 2] = lift.sum(-1)
    return out


def syn_parameters(
    n_grid: int = 25, noise_std: float = 0.15, seed: int = 0, clip_gamma: bool = False
) -> tuple[np.ndarray, np.random.Generator]:
    """``(n_grid^2, 3)`` triples ``(alpha, beta, gamma)`` of eq. (7.1) and the generator used."""
    values = np.linspace(-1.0, 1.0, n_grid)
    alpha, beta = (a.reshape(-1) for a in np.meshgrid(values, values, indexing="ij"))
    rng = np.random.default_rng(seed)
    gamma = 0.8 * alpha - 0.5 * beta + rng.normal(0.0, noise_std, size=alpha.shape)
    if clip_gamma:
        gamma = np.clip(gamma, -1.0, 1.0)
    return np.stack([alpha, beta, gamma], axis=1), rng


def make_syn(
    n_grid: int = 25,
    seed: int = 0,
    noise_std: float = 0.15,
    test_fraction: float = 0.09,
    max_bend_angle: float = np.pi / 2,
    fold_at: float = 0.5,
    subdivisions: int = SYN_SUBDIVISIONS,
    clip_gamma: bool = False,
) -> list[MeshSequence]:
    """The SYN dataset (§7.1.4) as one :class:`MeshSequence` named ``"syn"``.

    Defaults give 625 triangles x 153 vertices, 256 faces, 569 train / 56 test, attributes
    ``alpha``, ``beta``, ``gamma`` per frame.
    """
    params, rng = syn_parameters(n_grid, noise_std, seed, clip_gamma)
    bary, faces = triangle_grid(subdivisions)
    vertices = bend_triangle(params, bary, max_bend_angle, fold_at)
    n = len(params)
    split = np.full(n, "train", dtype=object)
    split[rng.choice(n, size=int(round(test_fraction * n)), replace=False)] = "test"
    return [
        MeshSequence(
            name="syn",
            faces=faces,
            vertices=vertices,
            split=split.tolist(),
            frame_labels=[f"syn-a{a:+.3f}-b{b:+.3f}" for a, b, _ in params],
            attributes={key: params[:, k].tolist() for k, key in enumerate(("alpha", "beta", "gamma"))},
            source=f"meshae.datasets.syn.make_syn(seed={seed})",
            units="unitless (triangle side 1)",
            info={
                "generator": "meshae.datasets.syn", "thesis": "§7.1.4, eq. (7.1)", "n_grid": n_grid,
                "seed": seed, "noise_std": noise_std, "test_fraction": test_fraction,
                "max_bend_angle": max_bend_angle, "fold_at": fold_at, "subdivisions": subdivisions, "clip_gamma": clip_gamma,
                "bending": "isometric cylindrical fold of each corner region b_k > fold_at, tip angle p_k * max_bend_angle",
            },
        )
    ]
