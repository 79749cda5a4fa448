"""Timings of the mesh metrics (meshae.geometry.metrics, §2.2.1). Prints; not a test.

    .venv/bin/python benchmarks/bench_metrics.py [--repeats 3]

* chamfer distance, eq. (2.4), 40k vs 40k random points (cKDTree, all cores);
* Hausdorff distance, eq. (2.5), GALLOP horse frame 0 vs frame 1 (8,431 vertices): exact
  point-to-surface (libigl) and to 100k surface samples; the value in [-1, 1]-normalized units
  and times |V_IR| as Table 7.1 reports it;
* debiased Sinkhorn OT, eq. (2.6), 5k vs 5k points (geomloss, tensorized, CPU), forward and
  forward + backward; and on the horse frames (8,431 vertices quantized to 5,000).

The horse needs the shared data (``MESHAE_SHARED_DATA``); without it those rows are skipped.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from meshae.geometry.metrics import (
    chamfer_distance,
    hausdorff_distance,
    mesh_chamfer_distance,
    reconstruction_error,
    sinkhorn_ot_distance,
    sinkhorn_ot_points,
)
from meshae.paths import shared_data_dir


def best_time(function, repeats: int):
    """Best wall time of ``repeats`` calls and the last result."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
    return min(times), result


def row(label: str, seconds: float, value: str = "") -> None:
    print(f"{label:<58s} {seconds:8.3f} s   {value}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads; best of {args.repeats}")

    rng = np.random.default_rng(0)
    cloud_a, cloud_b = rng.random((40_000, 3)), rng.random((40_000, 3))
    seconds, value = best_time(lambda: chamfer_distance(cloud_a, cloud_b), args.repeats)
    row("chamfer 40k vs 40k points", seconds, f"d_C = {value:.3e}")

    small_a, small_b = rng.random((5_000, 3)), rng.random((5_000, 3)) + 0.1
    seconds, value = best_time(lambda: sinkhorn_ot_points(small_a, small_b, blur=0.01), args.repeats)
    row("sinkhorn OT 5k vs 5k, blur 0.01, forward", seconds, f"d_OT = {value:.4e}")
    seconds, value = best_time(lambda: sinkhorn_ot_points(small_a, small_b, blur=0.05), args.repeats)
    row("sinkhorn OT 5k vs 5k, blur 0.05, forward", seconds, f"d_OT = {value:.4e}")

    def forward_backward():
        x = torch.tensor(small_a, requires_grad=True)
        loss = sinkhorn_ot_points(x, torch.tensor(small_b), blur=0.01)
        loss.backward()
        return float(loss.detach())

    seconds, value = best_time(forward_backward, args.repeats)
    row("sinkhorn OT 5k vs 5k, blur 0.01, forward + backward", seconds, f"d_OT = {value:.4e}")

    horse = shared_data_dir() / "gallop" / "irregular" / "horse_gallop.npz"
    if not horse.is_file():
        print(f"(horse rows skipped: {horse} not found)")
        return
    data = np.load(horse)
    # the thesis's [-1, 1] normalization over the whole Sumner sequence (§8.2, SOURCES.md)
    sumner = data["vertices"].astype(np.float64) * float(data["scale_to_sumner"])
    low, high = float(data["norm_min"]), float(data["norm_max"])
    frames = 2.0 * (sumner - low) / (high - low) - 1.0
    faces = data["faces"]
    frame0, frame1 = frames[0], frames[1]
    n = len(frame0)
    print(f"horse: {n} vertices, {len(faces)} faces, [-1, 1]-normalized")

    seconds, value = best_time(lambda: hausdorff_distance(frame0, faces, frame1, faces), args.repeats)
    row("hausdorff point-to-surface (libigl), frame 0 vs 1", seconds, f"d_H = {value:.4e}, x|V| = {n * value:.1f}")
    squared = value**2
    print(f"{'':<58s} {'':10s}   squared d_H = {squared:.4e}, x|V| = {n * squared:.3f}")
    seconds, value = best_time(
        lambda: hausdorff_distance(frame0, faces, frame1, faces, method="samples", n_samples=100_000), args.repeats
    )
    row("hausdorff to 100k samples (+ vertices), frame 0 vs 1", seconds, f"d_H = {value:.4e}")
    seconds, value = best_time(
        lambda: mesh_chamfer_distance((frame0, faces), (frame1, faces), n_samples=40_000), args.repeats
    )
    row("mesh chamfer, 40k samples each, frame 0 vs 1", seconds, f"d_C = {value:.4e}")
    seconds, value = best_time(
        lambda: sinkhorn_ot_distance(frame0, faces, frame1, faces, blur=0.01, max_points=5000), args.repeats
    )
    row("sinkhorn OT area-weighted, 8431 -> 5000 atoms, frame 0 vs 1", seconds, f"d_OT = {value:.4e}")
    print(f"{'':<58s} {'':10s}   RecErr(frame 0, frame 1) = {reconstruction_error(frame0, frame1):.3f}")


if __name__ == "__main__":
    main()
