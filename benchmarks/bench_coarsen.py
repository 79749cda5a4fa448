"""Coarsening benchmark: ``meshae.remesh.coarsen`` (§6.1) against ``fast_simplification`` (plain QEM, C++).

All in one run, side by side: ours before (``backend="python"``, the plain-Python contraction
loop that was the only one until issue 11) and after (``backend="numba"``, the same loop
compiled, the default), a hybrid (``fast_simplification`` down to ``k_nm = 10 k*`` faces, our
guarded loop the rest: measured and rejected, see below), ``fast_simplification`` itself, and the
authors' own base meshes (``gallop/semiregular/<a>/mesh_<a>_remesh_exp_r4_coarsenfinal.obj``,
made from the same reference pose). The shapes: the GALLOP reference poses of the horse
(16,843 F → 115) and the elephant (84,638 F → 120), the base-mesh sizes of the authors'
semi-regular meshes.

Reported per run: wall and CPU time, face count, topology (Euler characteristic, boundary and
non-manifold edges), the spread of edge lengths and face areas (std / mean: what the
regularizers (6.2)/(6.3) target), the distances between the irregular and the coarse surfaces in
percent of the bounding-box diagonal (mean and max vertex-to-surface distance in both directions;
the max of both is a vertex-sampled Hausdorff distance), via ``igl.point_mesh_squared_distance``,
RecErr as Table 7.1 measures it (eq. 8.1: the sum over the irregular vertices of the squared
distance to the coarse surface, both normalized to [-1, 1] by the irregular mesh's min/max), and
``same``: whether the coarse mesh equals ours-before bit for bit.

Before the tables, the one-off cost of the compiled loop in a fresh process is printed (importing
numba and loading its on-disk cache, or compiling when the cache is cold). A second table times
the cases of ``tests/remesh/test_coarsen.py`` whose speed those tests used to assert (wall-clock
limits do not belong in tests): the refusals of targets below what the topology allows (icosphere
→ 3 faces, torus → 6; formerly < 1 s and < 5 s wall) and the irregular GALLOP horse, frame 0 →
115 faces (formerly < 20 s CPU), beside ``fast_simplification`` on the same input. The former
limits are printed as ``budget``. A third compares the two backends on the test file's shapes.

Not a test: run by hand, e.g. ``.venv/bin/python benchmarks/bench_coarsen.py --regularized``
(``--cases-only`` for the second table alone).

On the shared 2-core build machine (2026-12-15, loaded by other jobs, load average ~4; the
compiled loop's cache warm), elephant → 120 faces: 11.3 s before, 0.50 s after (λ = 0; 16.6 s →
0.62 s with λ_E = λ_F = 1), fast_simplification 0.07 s; horse → 115: 1.8 s → 0.06 s (0.12 s with
λ = 1), fast_simplification 0.01 s. The first compiled call of a process costs ~0.4 s more (import
numba, load its cache): the elephant in a fresh process 0.85–0.92 s CPU. Before and after agree
bit for bit on every row (``same``), so quality is unchanged: manifold, χ = 1 / 2 as the authors'
base meshes, horse Hausdorff 3.15 % (theirs 3.19 %), elephant 10.6 % (theirs 10.4 %).
fast_simplification's results are non-manifold (8 / 3 non-manifold edges, χ = 11 / 5), and so is
the hybrid's elephant (2 non-manifold edges, χ = 4: its unguarded stretch makes non-manifold
structure the guard cannot undo), which is why the compiled loop, not the hybrid, is the default.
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


def first_call_cost() -> None:
    """Time the compiled loop's one-off cost: import numba, load (or build) its cache."""
    import trimesh

    from meshae.remesh.coarsen import coarsen

    sphere = trimesh.creation.icosphere(subdivisions=1)
    _, wall_s, cpu_s = timed(coarsen, sphere.vertices, sphere.faces, 20)
    print(f"first compiled call in this process (import numba, load/compile its cache): "
          f"{wall_s:.2f} s wall, {cpu_s:.2f} s cpu")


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
        runs = [(f"ours ({backend})", lambda b=backend: coarsen(vertices, faces, target, backend=b))
                for backend in ("python", "numba")]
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
            limit = f"{budget:g} s {kind}" if method.startswith("ours") else ""
            print(f"{name:34s} {method:20s} {wall_s:7.2f} {cpu_s:7.2f} {limit:>11s}  {outcome}")


def topology(faces: np.ndarray) -> tuple[int, int, int]:
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    unique, counts = np.unique(edges, axis=0, return_counts=True)
    euler = len(np.unique(faces)) - len(unique) + len(faces)
    return euler, int((counts == 1).sum()), int((counts > 2).sum())


def quality(vertices, faces, coarse_vertices, coarse_faces) -> dict[str, float]:
    import igl

    from meshae.geometry.mesh import face_areas
    from meshae.geometry.normalize import normalize_to_unit_cube

    tri = coarse_vertices[coarse_faces]
    lengths = np.linalg.norm(tri - np.roll(tri, -1, axis=1), axis=2).ravel()
    areas = face_areas(coarse_vertices, coarse_faces)
    diagonal = np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0))
    to_coarse = np.sqrt(igl.point_mesh_squared_distance(vertices, coarse_vertices, coarse_faces)[0])
    to_fine = np.sqrt(igl.point_mesh_squared_distance(coarse_vertices, vertices, faces)[0])
    _, params = normalize_to_unit_cube(vertices, keep_aspect=True, method="minmax")
    unit, unit_coarse = params.apply(vertices), params.apply(coarse_vertices)
    rec_err = igl.point_mesh_squared_distance(unit, unit_coarse, coarse_faces)[0].sum()
    return {
        "edge_cv": float(lengths.std() / lengths.mean()),
        "area_cv": float(areas.std() / areas.mean()),
        "mean_dist_pct": float(100 * to_coarse.mean() / diagonal),
        "hausdorff_pct": float(100 * max(to_coarse.max(), to_fine.max()) / diagonal),
        "rec_err": float(rec_err),
    }


def read_obj(path) -> tuple[np.ndarray, np.ndarray]:
    import trimesh

    mesh = trimesh.load(path, process=False, maintain_order=True)
    return np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64)


def hybrid(vertices, faces, target, **weights):
    """fast_simplification (plain QEM, no guard, no regularizers) to ``10 k*``, ours the rest."""
    import fast_simplification

    from meshae.remesh.coarsen import coarsen

    middle_vertices, middle_faces = fast_simplification.simplify(
        vertices, faces.astype(np.int32), target_count=10 * target
    )
    return coarsen(middle_vertices, np.asarray(middle_faces, dtype=np.int64), target, **weights)


def shape_table(shapes, weight_sets) -> None:
    """Ours before/after, the hybrid, fast_simplification and the authors' base mesh per shape."""
    import fast_simplification

    from meshae.paths import shared_data_dir
    from meshae.remesh.coarsen import coarsen

    header = (
        f"{'shape':9s} {'method':30s} {'wall s':>7s} {'cpu s':>7s} {'F':>5s} {'chi':>4s} {'bd':>4s} "
        f"{'nm':>4s} {'edge cv':>8s} {'area cv':>8s} {'mean %':>7s} {'Haus %':>7s} {'RecErr':>8s} {'same':>5s}"
    )
    print(header)
    for shape in shapes:
        folder = shared_data_dir() / "gallop"
        vertices, faces = read_obj(folder / "reference" / shape / f"{shape}-gallop-reference.obj")
        authors = read_obj(folder / "semiregular" / shape / f"mesh_{shape}_remesh_exp_r4_coarsenfinal.obj")
        target = TARGETS[shape]
        rows = []
        for label, weights in weight_sets:
            before = None
            for backend, when in (("python", "before"), ("numba", "after")):
                result, wall_s, cpu_s = timed(coarsen, vertices, faces, target, backend=backend, **weights)
                if before is None:
                    before, same = result, ""
                else:
                    same = "yes" if _same(before, result) else "NO"
                rows.append((f"ours {when} ({backend}) {label}", wall_s, cpu_s, result.vertices, result.faces, same))
            result, wall_s, cpu_s = timed(hybrid, vertices, faces, target, **weights)
            rows.append((f"hybrid fs->10k*, ours {label}", wall_s, cpu_s, result.vertices, result.faces, ""))
        (fs_vertices, fs_faces), wall_s, cpu_s = timed(
            fast_simplification.simplify, vertices, faces.astype(np.int32), target_count=target
        )
        rows.append(("fast_simplification", wall_s, cpu_s, fs_vertices, np.asarray(fs_faces, dtype=np.int64), ""))
        rows.append(("authors' base mesh", float("nan"), float("nan"), *authors, ""))
        for name, wall_s, cpu_s, coarse_vertices, coarse_faces, same in rows:
            euler, boundary, nonmanifold = topology(coarse_faces)
            q = quality(vertices, faces, coarse_vertices, coarse_faces)
            print(
                f"{shape:9s} {name:30s} {wall_s:7.2f} {cpu_s:7.2f} {len(coarse_faces):5d} {euler:4d} {boundary:4d} "
                f"{nonmanifold:4d} {q['edge_cv']:8.3f} {q['area_cv']:8.3f} {q['mean_dist_pct']:7.3f} "
                f"{q['hausdorff_pct']:7.3f} {q['rec_err']:8.3f} {same:>5s}"
            )


def _same(a, b) -> bool:
    return (
        np.array_equal(a.faces, b.faces) and np.array_equal(a.vertices, b.vertices)
        and np.array_equal(a.vertex_map, b.vertex_map)
    )


def backend_table() -> None:
    """Both backends on the shapes of ``tests/remesh/test_coarsen.py``: time, quality, equality."""
    import trimesh

    from meshae.remesh.coarsen import coarsen

    def grid(n, warp=False):
        x, y = np.meshgrid(np.linspace(0, 1, n + 1), np.linspace(0, 1, n + 1), indexing="ij")
        x = x**2 if warp else x
        idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
        a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
        faces = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
        return np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)]), faces

    sphere = trimesh.creation.icosphere(subdivisions=4)
    small, second = trimesh.creation.icosphere(subdivisions=3), trimesh.creation.icosphere(2, radius=0.5)
    pair = (np.vstack([small.vertices, second.vertices + [3.0, 0, 0]]),
            np.vstack([small.faces, second.faces + len(small.vertices)]))
    plane, warped = grid(30), grid(30, warp=True)
    cases = [
        ("icosphere(4) -> 100", sphere.vertices, sphere.faces, 100, {}),
        ("plane 30 -> 200, λE=1", *plane, 200, {"edge_weight": 1.0}),
        ("warped plane -> 200, λF=10", *warped, 200, {"area_weight": 10.0}),
        ("two spheres -> 60", *pair, 60, {}),
        ("plane 12 -> 40, no border quadrics", *grid(12), 40, {"edge_weight": 1.0, "preserve_boundary": False}),
    ]
    print(f"{'case':36s} {'python s':>8s} {'numba s':>8s} {'F':>5s} {'Haus %':>7s} {'RecErr':>9s} {'same':>5s}")
    for name, vertices, faces, target, weights in cases:
        before, _, cpu_before = timed(coarsen, vertices, faces, target, backend="python", **weights)
        after, _, cpu_after = timed(coarsen, vertices, faces, target, backend="numba", **weights)
        q = quality(np.asarray(vertices, float), np.asarray(faces), after.vertices, after.faces)
        print(f"{name:36s} {cpu_before:8.3f} {cpu_after:8.3f} {len(after.faces):5d} {q['hausdorff_pct']:7.3f} "
              f"{q['rec_err']:9.5f} {'yes' if _same(before, after) else 'NO':>5s}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shapes", nargs="+", default=list(TARGETS), choices=list(TARGETS))
    parser.add_argument("--edge-weight", type=float, default=0.0, help="λ_E of our coarsening")
    parser.add_argument("--area-weight", type=float, default=0.0, help="λ_F of our coarsening")
    parser.add_argument("--regularized", action="store_true", help="also run ours with λ_E=1, λ_F=1")
    parser.add_argument("--cases-only", action="store_true", help="only the table of the tests' cases")
    args = parser.parse_args()

    print(f"machine: {platform.processor() or platform.machine()}, python {platform.python_version()}")
    first_call_cost()
    print()
    case_timings()
    if args.cases_only:
        return
    print()
    weight_sets = [(f"λE={args.edge_weight:g} λF={args.area_weight:g}",
                    dict(edge_weight=args.edge_weight, area_weight=args.area_weight))]
    if args.regularized:
        weight_sets.append(("λE=1 λF=1", dict(edge_weight=1.0, area_weight=1.0)))
    shape_table(args.shapes, weight_sets)
    print()
    backend_table()


if __name__ == "__main__":
    main()
