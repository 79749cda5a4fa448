"""Time every stage of the semi-regular remeshing pipeline (§7.2) on GALLOP shapes.

    .venv/bin/python benchmarks/bench_remesh.py                      # horse and elephant, configured iterations
    .venv/bin/python benchmarks/bench_remesh.py --shapes horse --l3-iterations 100 --l4-iterations 20
    .venv/bin/python benchmarks/bench_remesh.py --ot-only             # Sinkhorn step time vs points

Stages: coarsen (§6.1) → subdivide to level 3 → fit L3 (chamfer / geodesic chamfer) → refine →
fit L4 (OT) → project (iii) → parametrize (§6.2.4); plus the time per optimization step of each
loss. Settings come from conf/remesh/gallop_<shape>.yaml (composed with Hydra); the CPU load of
the machine is printed because the 2 cores are shared.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import replace

import numpy as np
import torch

from meshae.paths import shared_data_dir


def _sinkhorn_step_times(points: list[int], blur: float, scaling: float, repeats: int) -> None:
    """Forward + backward of the debiased Sinkhorn divergence, our numba kernels beside geomloss's
    tensorized backend (the reference) in the same run, with the relative difference of the values."""
    from meshae.remesh.losses import SinkhornLoss

    backends = {name: SinkhornLoss(blur=blur, scaling=scaling, backend=name) for name in ("numba", "tensorized")}
    generator = torch.Generator().manual_seed(0)
    print(f"Sinkhorn (blur={blur}, scaling={scaling}), forward+backward, best of {repeats}: numba (ours) | geomloss tensorized")
    for n in points:
        x = (torch.rand(n, 3, generator=generator) * 2 - 1).requires_grad_()
        y = torch.rand(n, 3, generator=generator) * 2 - 1
        best, values = {}, {}
        for name, loss in backends.items():
            times = []
            for _ in range(repeats):
                began = time.perf_counter()
                value = loss(x, y)
                value.backward()
                times.append(time.perf_counter() - began)
            best[name], values[name] = min(times), float(value.detach())
        print(f"  {n:>5} vs {n:<5} points: {best['numba']:.3f} s | {best['tensorized']:.3f} s "
              f"({best['tensorized'] / best['numba']:.1f}x), values differ by "
              f"{abs(values['numba'] - values['tensorized']) / abs(values['tensorized']):.1e} (relative)")


def bench_shape(shape: str, l3_iterations: int | None, l4_iterations: int | None) -> dict[str, float]:
    from meshae.datasets.gallop import load_gallop
    from meshae.geometry.normalize import normalize_to_unit_cube
    from meshae.remesh.fit import FitTarget, fit_semiregular
    from meshae.remesh.parametrize import parametrize
    from meshae.remesh.pipeline import _coarsen
    from meshae.remesh.project import project_to_surface
    from meshae.remesh.subdivide import subdivide

    from meshae.run.remesh_folder import load_remesh_config

    config = load_remesh_config(f"gallop_{shape}")
    stages = list(config.stages)
    if l3_iterations is not None:
        stages[0] = replace(stages[0], iterations=l3_iterations)
    if l4_iterations is not None:
        stages[1:] = [replace(stage, iterations=l4_iterations) for stage in stages[1:]]
    sequence = load_gallop(shared_data_dir() / "gallop", [shape])[0]
    vertices, _ = normalize_to_unit_cube(sequence.vertices[0].astype(np.float64), method="centered")
    faces = sequence.faces.astype(np.int64)
    times: dict[str, float] = {}

    def timed(name, function, *args):
        began = time.perf_counter()
        value = function(*args)
        times[name] = time.perf_counter() - began
        return value

    base_vertices, base_faces, _, _ = timed("coarsen", _coarsen, vertices, faces, config.coarsen)
    sr = timed("subdivide", subdivide, base_vertices, base_faces, config.start_level)
    target = timed("fit target (samples)", FitTarget, vertices, faces, config.pool_size, config.seed)
    records = []
    for stage, level in zip(stages, config.levels):
        while sr.level < level:
            sr = sr.refine()
        if stage.loss == "geodesic_chamfer":
            timed("geodesic weights (6.8)", target.geodesic_weights, stage.t_geod, stage.n_landmarks)
        name = f"fit L{level} {stage.loss} ({stage.ir_samples if stage.loss != 'ot' else f'{stage.ot_points} points'}) x{stage.iterations}"
        sr, record = timed(name, fit_semiregular, sr, target, stage)
        records.append((f"L{level} {stage.loss}", record))
    projected = timed("project", project_to_surface, sr.vertices, vertices, faces)
    timed("parametrize", parametrize, projected.points, sr.faces, vertices, faces)
    print(f"\n{shape}: |V_IR| = {len(vertices)}, base faces = {len(base_faces)}, SR L4 = {sr.n_vertices} V / {sr.n_faces} F")
    for name, seconds in times.items():
        print(f"  {name:<34} {seconds:8.2f} s")
    for label, record in records:
        print(f"  {label}: {record.iterations} steps ({record.stop_reason}), "
              f"{1000 * record.seconds / max(record.iterations, 1):.0f} ms/step")
    print(f"  total {sum(times.values()):.1f} s")
    return times


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--shapes", nargs="+", default=["horse", "elephant"], choices=["horse", "camel", "elephant"])
    parser.add_argument("--l3-iterations", type=int, default=None, help="override the configured L3 iterations")
    parser.add_argument("--l4-iterations", type=int, default=None, help="override the configured L4 iterations")
    parser.add_argument("--ot-points", type=int, nargs="+", default=[1000, 3000])
    parser.add_argument("--ot-only", action="store_true", help="only the Sinkhorn step timing")
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads (1 is fastest on a busy 2-core box)")
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)
    from meshae.remesh.sinkhorn import set_threads

    set_threads(args.threads)
    print(f"torch {torch.__version__}, {args.threads} thread(s), load average {os.getloadavg()[0]:.2f} "
          f"on {os.cpu_count()} CPUs, CUDA {'yes' if torch.cuda.is_available() else 'no'}")
    _sinkhorn_step_times(args.ot_points, blur=0.01, scaling=0.5, repeats=2)
    if args.ot_only:
        return
    if not (shared_data_dir() / "gallop").is_dir():
        sys.exit(f"GALLOP meshes not found under {shared_data_dir()} (set MESHAE_SHARED_DATA)")
    for shape in args.shapes:
        bench_shape(shape, args.l3_iterations, args.l4_iterations)
    print(f"\nload average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
