"""Correspondence on GALLOP: unsupervised maps (times, quality) and the CCLB reconstructions of Fig. 2.6.

1. Nearest-neighbour back-ends on real spectral embeddings, aligned (horse frame 0 -> 20, exact
   map) and not (horse vs camel, C = I): cKDTree vs the chunked brute force per dimension
   (sets ``maps.KDTREE_MAX_DIM``).
2. Unsupervised map horse frame 0 -> frame 20 (ground truth: the identity), stage by stage, with
   the geodesic error / sqrt(area): subsampled (default) and full ZoomOut, without the
   orientation term, the closed-form eq. (4.1) map; our ZoomOut against pyFM's ``zoomout_refine``.
3. Unsupervised maps horse -> camel and camel -> elephant (frame 0): stage times.
4. Fig. 2.6: the three animals' frame 0, unsupervised maps between all ordered pairs
   (``k_final = 105``; three variants: the default descriptor pipeline, an extrinsic start +
   ZoomOut, extrinsic nearest neighbours alone), a fully connected FMN, Algorithm 1 with
   ``k1 = k2 + 5``; relative reconstruction error ``||Phi Y~ Y~^+ Phi^+ V - V|| / ||V - mean V||``
   for k2 in {5, 10, 20, 50, 100}, and the plain spectral reconstruction with k2 eigenvectors.

Not a test: ``OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_correspondence.py`` (about
10 minutes on 2 busy cores; ``--skip-fig`` leaves part 4 out). Caches go to a temporary folder.
Full ZoomOut (all vertices) camel -> elephant, measured once and left out here: 215 s.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

ANIMAL_FILES = {"horse": "horse_gallop.npz", "camel": "camel_gallop_derived.npz", "elephant": "elephant_gallop.npz"}


def timed(function, *args, **kwargs):
    start = time.perf_counter()
    result = function(*args, **kwargs)
    return result, time.perf_counter() - start


def best_of(repeats, function, *args, **kwargs):
    times = []
    for _ in range(repeats):
        result, seconds = timed(function, *args, **kwargs)
        times.append(seconds)
    return result, min(times)


def load(root: Path, animal: str, frame: int = 0):
    with np.load(root / "gallop" / "irregular" / ANIMAL_FILES[animal], allow_pickle=False) as data:
        return data["vertices"][frame].astype(np.float64), data["faces"].astype(np.int64)


def staged_map(maps, V1, F1, V2, F2, k_init=30, k_final=100, step=5, samples=2000):
    """unsupervised_p2p_map's stages, timed one by one (same defaults; samples=None: full ZoomOut)."""
    stages = {}
    (V1n, b1), stages["bases"] = timed(maps.unit_area_basis, V1, F1, k_final, "robust", True)
    (V2n, b2), t = timed(maps.unit_area_basis, V2, F2, k_final, "robust", True)
    stages["bases"] += t
    (d1, d2), stages["wks"] = timed(lambda: tuple(maps._descriptors(b, "wks", 100, 5) for b in (b1, b2)))
    c0, stages["fmap fit"] = timed(maps.descriptor_fmap, b1, b2, d1, d2, k=k_init, meshes=((V1n, F1), (V2n, F2)))
    subsample = None
    if samples is not None:
        subsample, stages["FPS"] = timed(
            lambda: (maps.farthest_point_sampling(V1n, samples), maps.farthest_point_sampling(V2n, samples))
        )
    c, stages["zoomout"] = timed(maps.zoomout, c0, b1, b2, k_final, step, samples=subsample)
    p2p, stages["p2p"] = timed(maps.fmap_to_p2p, c, b1, b2)
    return maps.UnsupervisedMap(p2p, c, b1, b2, c0), stages


def print_stages(title, stages):
    print(f"{title}: " + ", ".join(f"{name} {seconds:.1f} s" for name, seconds in stages.items())
          + f"; total {sum(stages.values()):.1f} s")


def part_nearest(maps, V, F, camel):
    from scipy.spatial import cKDTree

    from meshae.geometry.spectral import spectral_basis

    b0, b1 = maps.normalize_basis(spectral_basis(V[0], F, 100)), maps.normalize_basis(spectral_basis(V[1], F, 100))
    identity = np.arange(V[0].shape[0])
    print("\n1. nearest neighbours (seconds, best of 3)")
    print("   aligned: horse frame 0 embedding Phi_0 C^T vs frame 20 (8,431 x 8,431, exact map)")
    print(f"   {'dim':>4} {'cKDTree':>8} {'brute':>8}  agree")
    for dim in (8, 20, 30, 40, 50, 60, 80, 100):
        fmap = maps.p2p_to_fmap(b0, b1, identity, dim, dim)
        reference, queries = b0.evecs[:, :dim] @ fmap.T, b1.evecs[:, :dim]
        tree, t_tree = best_of(3, lambda: cKDTree(reference).query(queries, workers=1)[1])
        brute, t_brute = best_of(3, maps._brute_nearest, reference, queries)
        print(f"   {dim:>4} {t_tree:>8.2f} {t_brute:>8.2f}  {np.mean(tree == brute):.4f}")
    b_camel = maps.normalize_basis(spectral_basis(camel[0], camel[1], 40))
    print("   not aligned: horse Phi (8,431 reference) vs camel Phi (21,887 queries), C = I (a bad map)")
    for dim in (8, 20, 30):
        reference, queries = b0.evecs[:, :dim], b_camel.evecs[:, :dim]
        _, t_tree = best_of(1, lambda: cKDTree(reference).query(queries, workers=1)[1])
        _, t_brute = best_of(1, maps._brute_nearest, reference, queries)
        print(f"   {dim:>4} {t_tree:>8.2f} {t_brute:>8.2f}")


def part_horse(maps, V, F):
    import pyFM.refine.zoomout as pyfm_zoomout

    print("\n2. unsupervised map horse frame 0 -> frame 20 (truth: identity), "
          "geodesic error / sqrt(area), 1000 samples")
    identity = np.arange(V.shape[1])
    for samples in (2000, None):
        result, stages = staged_map(maps, V[0], F, V[20], F, samples=samples)
        label = f"ZoomOut on {samples} FPS samples (default)" if samples else "ZoomOut on all vertices"
        print_stages(f"   {label}", stages)
        error, t_error = timed(maps.geodesic_map_error, V[0], F, result.p2p, identity, n_samples=1000)
        print(f"      error {error:.4f}; error evaluation {t_error:.1f} s")
    initial = maps.fmap_to_p2p(result.fmap_init, result.basis_source, result.basis_target)
    error_initial = maps.geodesic_map_error(V[0], F, initial, identity, n_samples=1000)
    print(f"   descriptor map before ZoomOut: {error_initial:.4f}")
    no_orient = maps.unsupervised_p2p_map(V[0], F, V[20], F, weights=maps.FmapWeights(orient=0.0))
    print(f"   default pipeline without the orientation term: "
          f"{maps.geodesic_map_error(V[0], F, no_orient.p2p, identity, 1000):.4f}")
    closed = maps.descriptor_fmap(
        result.basis_source, result.basis_target, maps._descriptors(result.basis_source, "wks", 100, 5),
        maps._descriptors(result.basis_target, "wks", 100, 5), k=30, method="closed_form",
    )
    closed_p2p = maps.fmap_to_p2p(closed, result.basis_source, result.basis_target)
    print(f"   closed-form eq. (4.1) descriptor map (no ZoomOut): "
          f"{maps.geodesic_map_error(V[0], F, closed_p2p, identity, 1000):.4f}")
    b1, b2 = result.basis_source, result.basis_target
    ours, t_ours = best_of(2, maps.zoomout, result.fmap_init, b1, b2, 100, 5)
    theirs, t_theirs = best_of(
        2, pyfm_zoomout.zoomout_refine, result.fmap_init, b1.evecs, b2.evecs, nit=14, step=5, A2=b2.mass, n_jobs=1
    )
    print(f"   full ZoomOut 30 -> 100 step 5: ours {t_ours:.1f} s, pyFM zoomout_refine {t_theirs:.1f} s "
          f"(best of 2), max |C_ours - C_pyFM| = {np.abs(ours - theirs).max():.1e}")


def part_animals(maps, root):
    print("\n3. unsupervised maps between animals, frame 0 (defaults: k 30 -> 100, ZoomOut step 5 on 2000 samples)")
    meshes = {animal: load(root, animal) for animal in ANIMAL_FILES}
    for source, target in (("horse", "camel"), ("camel", "elephant")):
        _, stages = staged_map(maps, *meshes[source], *meshes[target])
        n_s, n_t = meshes[source][0].shape[0], meshes[target][0].shape[0]
        print_stages(f"   {source} ({n_s} V) -> {target} ({n_t} V)", stages)
    return meshes


def part_fig_2_6(maps, meshes):
    from meshae.correspondence import FunctionalMapNetwork, SpectralPooling, canonical_consistent_latent_basis

    animals = list(ANIMAL_FILES)
    print("\n4. Fig. 2.6: CCLB reconstruction ||Phi Y~ Y~^+ Phi^+ V - V|| / ||V - mean V|| of the three animals "
          "(frame 0), FMN fully connected, k1 = k2 + 5")
    variants = {
        "default (WKS map + ZoomOut)": {},
        "extrinsic init (k_init 10) + ZoomOut": {"init": "extrinsic", "k_init": 10},
        "extrinsic nearest neighbours, no ZoomOut": {"init": "extrinsic", "refine": False},
    }
    spectral_rows = None
    for label, options in variants.items():
        p2p, bases = {}, {}
        began = time.perf_counter()
        for i, a in enumerate(animals):
            for j, b in enumerate(animals):
                if i != j:
                    result = maps.unsupervised_p2p_map(*meshes[a], *meshes[b], k_final=105, **options)
                    p2p[(i, j)] = result.p2p
                    bases[i], bases[j] = result.basis_source, result.basis_target
        elapsed = time.perf_counter() - began
        round_trips = []
        for i, j in ((0, 1), (0, 2), (1, 2)):
            identity = np.arange(meshes[animals[i]][0].shape[0])
            round_trips.append(maps.geodesic_map_error(*meshes[animals[i]], p2p[(i, j)][p2p[(j, i)]], identity, 300))
        print(f"\n   {label}: 6 maps in {elapsed:.0f} s; round-trip geodesic error a -> b -> a "
              f"(h-c, h-e, c-e): " + ", ".join(f"{e:.3f}" for e in round_trips))
        network = FunctionalMapNetwork.from_p2p([bases[i] for i in range(3)], p2p, names=animals)
        header = " ".join(f"{a:>9}" for a in animals)
        print(f"   {'k2':>4} | {header} | Alg. 1 s")
        rows = []
        for k2 in (5, 10, 20, 50, 100):
            cclb, t_cclb = timed(canonical_consistent_latent_basis, network, k2=k2)
            pooling = SpectralPooling.from_cclb(network, cclb)
            errors, spectral = [], []
            for i, a in enumerate(animals):
                vertices = meshes[a][0]
                norm = np.linalg.norm(vertices - vertices.mean(0))
                errors.append(np.linalg.norm(pooling.reconstruct(i, vertices) - vertices) / norm)
                phi, mass = network.bases[i].evecs[:, :k2], network.bases[i].mass
                spectral.append(np.linalg.norm(phi @ (phi.T @ (mass[:, None] * vertices)) - vertices) / norm)
            rows.append(spectral)
            print(f"   {k2:>4} | " + " ".join(f"{e:>9.4f}" for e in errors) + f" | {t_cclb:.2f}")
        spectral_rows = rows
    print("\n   spectral reconstruction Phi Phi^+ V with k2 eigenvectors (Fig. 2.5), for comparison")
    for k2, spectral in zip((5, 10, 20, 50, 100), spectral_rows):
        print(f"   {k2:>4} | " + " ".join(f"{e:>9.4f}" for e in spectral))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-fig", action="store_true", help="leave out the Fig. 2.6 part (6 maps)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="meshae-bench-") as cache:
        os.environ["MESHAE_CACHE"] = cache
        from meshae.correspondence import maps
        from meshae.paths import shared_data_dir

        root = Path(shared_data_dir())
        with np.load(root / "gallop" / "irregular" / ANIMAL_FILES["horse"], allow_pickle=False) as data:
            V, F = data["vertices"].astype(np.float64), data["faces"].astype(np.int64)
        print(f"{os.cpu_count()} CPUs, OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS')}, "
              f"load average {os.getloadavg()[0]:.1f}; KDTREE_MAX_DIM = {maps.KDTREE_MAX_DIM}")
        part_nearest(maps, V[[0, 20]], F, load(root, "camel"))
        part_horse(maps, V, F)
        meshes = part_animals(maps, root)
        if not args.skip_fig:
            part_fig_2_6(maps, meshes)
        print(f"\nload average at the end {os.getloadavg()[0]:.1f}; process CPU time {time.process_time():.0f} s")


if __name__ == "__main__":
    main()
