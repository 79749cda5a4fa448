"""Coarsening benchmark: ``meshae.remesh.coarsen`` (§6.1) against ``fast_simplification`` (plain QEM, C++).

Both reduce the GALLOP reference pose of the horse (16,843 F → 115) and the elephant
(84,638 F → 120), the base-mesh sizes of the authors' semi-regular meshes; the authors' own base
meshes (``gallop/semiregular/<a>/mesh_<a>_remesh_exp_r4_coarsenfinal.obj``, made from the same
reference pose) are scored beside them. Reported per run: wall and CPU time,
face count, topology (Euler characteristic, boundary and non-manifold edges), the spread of
edge lengths and face areas (std / mean: what the regularizers (6.2)/(6.3) target), and the
distances between the irregular and the coarse surfaces in percent of the bounding-box
diagonal (mean and max vertex-to-surface distance in both directions; the max of both is a
vertex-sampled Hausdorff distance), via ``igl.point_mesh_squared_distance``.

A second table times the cases of ``tests/remesh/test_coarsen.py`` whose speed those tests
used to assert (wall-clock limits do not belong in tests): the refusals of targets below what
the topology allows (icosphere → 3 faces, torus → 6; formerly < 1 s and < 5 s wall) and the
irregular GALLOP horse, frame 0 → 115 faces (formerly < 20 s CPU), the last beside
``fast_simplification`` on the same input. The former limits are printed as ``budget``.

Not a test: run by hand, e.g. ``.venv/bin/python benchmarks/bench_coarsen.py --regularized``
(``--cases-only`` for the second table alone).
On the shared 2-core build machine (2026-12-15, under load, so CPU seconds are the fair
figure) ours took 2.5 s CPU on the horse and 12.8 s on the elephant (λ = 0; 5.0 s / 23.1 s with
λ_E = λ_F = 1) against 0.02 s / 0.09 s for fast_simplification, whose results are non-manifold
(8 / 3 non-manifold edges, χ = 11 / 5) where ours (λ = 0) are manifold
(χ = 1 / 2, as the authors' base meshes) and match the authors' base meshes in edge spread and distance (horse Hausdorff
3.15 % vs their 3.19 %, elephant 10.6 % vs 10.4 %).
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np

TARGETS = {"horse": 115, "elephant": 120}


def timed(function, *args, **kwargs):
    """``(result or the raised ValueError, wall s, cpu s)``."""
    wall, cpu = time.perf_counter(), time.process_time()
    try:
        result = function(*args, **kwargs)
    except ValueError as error:
        result = error
    return result, time.perf_counter() - wall, time.process_time() - cpu


def case_timings() -> None:
    """Time the cases whose speed ``tests/remesh/test_coarsen.py`` used to assert."""
    import fast_simplification
    import trimesh

    from meshae.paths import shared_data_dir
    from meshae.remesh.coarsen import coarsen

    sphere = trimesh.creation.icosphere(subdivisions=2)
    torus = trimesh.creation.torus(1.0, 0.3, major_sections=16, minor_sections=8)
    cases = [
        ("icosphere(2) -> 3 F (refused)", "wall", 1.0, sphere.vertices, sphere.faces, 3, False),
        ("torus 16x8 -> 6 F (refused)", "wall", 5.0, torus.vertices, torus.faces, 6, False),
    ]
    horse = shared_data_dir() / "gallop" / "irregular" / "horse_gallop.npz"
    if horse.exists():
        with np.load(horse) as data:
            vertices, faces = data["vertices"][0].astype(np.float64), np.asarray(data["faces"], dtype=np.int64)
        cases.append(("horse irregular frame 0 -> 115 F", "cpu", 20.0, vertices, faces, 115, True))
    else:
        print(f"(no {horse}: the horse case is skipped)")
    print(f"{'case':34s} {'method':20s} {'wall s':>7s} {'cpu s':>7s} {'budget':>11s}  outcome")
    for name, kind, budget, vertices, faces, target, reference in cases:
        runs = [("ours", lambda: coarsen(vertices, faces, target))]
        if reference:
            runs.append(("fast_simplification", lambda: fast_simplification.simplify(
                vertices, faces.astype(np.int32), target_count=target)))
        for method, run in runs:
            result, wall_s, cpu_s = timed(run)
            if isinstance(result, ValueError):
                outcome = f"ValueError: {str(result)[:60]}"
            else:
                n_faces = len(result.faces) if hasattr(result, "faces") else len(result[1])
                outcome = f"{n_faces} F"
            limit = f"{budget:g} s {kind}" if method == "ours" else ""
            print(f"{name:34s} {method:20s} {wall_s:7.2f} {cpu_s:7.2f} {limit:>11s}  {outcome}")


def topology(faces: np.ndarray) -> tuple[int, int, int]:
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    unique, counts = np.unique(edges, axis=0, return_counts=True)
    euler = len(np.unique(faces)) - len(unique) + len(faces)
    return euler, int((counts == 1).sum()), int((counts > 2).sum())


def quality(vertices, faces, coarse_vertices, coarse_faces) -> dict[str, float]:
    import igl

    from meshae.geometry.mesh import face_areas

    tri = coarse_vertices[coarse_faces]
    lengths = np.linalg.norm(tri - np.roll(tri, -1, axis=1), axis=2).ravel()
    areas = face_areas(coarse_vertices, coarse_faces)
    diagonal = np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0))
    to_coarse = np.sqrt(igl.point_mesh_squared_distance(vertices, coarse_vertices, coarse_faces)[0])
    to_fine = np.sqrt(igl.point_mesh_squared_distance(coarse_vertices, vertices, faces)[0])
    return {
        "edge_cv": float(lengths.std() / lengths.mean()),
        "area_cv": float(areas.std() / areas.mean()),
        "mean_dist_pct": float(100 * to_coarse.mean() / diagonal),
        "hausdorff_pct": float(100 * max(to_coarse.max(), to_fine.max()) / diagonal),
    }


def read_obj(path) -> tuple[np.ndarray, np.ndarray]:
    import trimesh

    mesh = trimesh.load(path, process=False, maintain_order=True)
    return np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shapes", nargs="+", default=list(TARGETS), choices=list(TARGETS))
    parser.add_argument("--edge-weight", type=float, default=0.0, help="λ_E of our coarsening")
    parser.add_argument("--area-weight", type=float, default=0.0, help="λ_F of our coarsening")
    parser.add_argument("--regularized", action="store_true", help="also run ours with λ_E=1, λ_F=1")
    parser.add_argument("--cases-only", action="store_true", help="only the table of the tests' cases")
    args = parser.parse_args()

    import fast_simplification

    from meshae.paths import shared_data_dir
    from meshae.remesh.coarsen import coarsen

    print(f"machine: {platform.processor() or platform.machine()}, python {platform.python_version()}")
    case_timings()
    if args.cases_only:
        return
    print()
    header = (
        f"{'shape':9s} {'method':28s} {'wall s':>7s} {'cpu s':>7s} {'F':>5s} {'chi':>4s} {'bd':>4s} "
        f"{'nm':>4s} {'edge cv':>8s} {'area cv':>8s} {'mean %':>7s} {'Haus %':>7s}"
    )
    print(header)
    for shape in args.shapes:
        folder = shared_data_dir() / "gallop"
        vertices, faces = read_obj(folder / "reference" / shape / f"{shape}-gallop-reference.obj")
        authors = read_obj(folder / "semiregular" / shape / f"mesh_{shape}_remesh_exp_r4_coarsenfinal.obj")
        target = TARGETS[shape]
        runs = [(f"ours λE={args.edge_weight:g} λF={args.area_weight:g}", dict(edge_weight=args.edge_weight, area_weight=args.area_weight))]
        if args.regularized:
            runs.append(("ours λE=1 λF=1", dict(edge_weight=1.0, area_weight=1.0)))
        results = []
        for name, weights in runs:
            wall, cpu = time.perf_counter(), time.process_time()
            result = coarsen(vertices, faces, target, **weights)
            results.append((name, time.perf_counter() - wall, time.process_time() - cpu, result.vertices, result.faces))
        wall, cpu = time.perf_counter(), time.process_time()
        fs_vertices, fs_faces = fast_simplification.simplify(
            vertices, faces.astype(np.int32), target_count=target
        )
        results.append(
            ("fast_simplification", time.perf_counter() - wall, time.process_time() - cpu, fs_vertices, np.asarray(fs_faces, dtype=np.int64))
        )
        results.append(("authors' base mesh", float("nan"), float("nan"), *authors))
        for name, wall_s, cpu_s, coarse_vertices, coarse_faces in results:
            euler, boundary, nonmanifold = topology(coarse_faces)
            q = quality(vertices, faces, coarse_vertices, coarse_faces)
            print(
                f"{shape:9s} {name:28s} {wall_s:7.2f} {cpu_s:7.2f} {len(coarse_faces):5d} {euler:4d} {boundary:4d} "
                f"{nonmanifold:4d} {q['edge_cv']:8.3f} {q['area_cv']:8.3f} {q['mean_dist_pct']:7.3f} {q['hausdorff_pct']:7.3f}"
            )


if __name__ == "__main__":
    main()
