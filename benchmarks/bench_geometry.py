"""Timing of the geometry core on the GALLOP elephant, frame 0 (42,321 V / 84,638 F).

Measures the spectral basis (robust Laplacian build + shift-invert eigsh, cold; then the
cached load) and the heat-method geodesic solver (set-up, one source, many sources).
Not a test: run by hand, e.g. ``.venv/bin/python benchmarks/bench_geometry.py``.
The cold run writes its cache entry into a temporary folder (``MESHAE_CACHE``), never
into ``data/cache``.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np


def timed(function, *args, **kwargs):
    start = time.perf_counter()
    result = function(*args, **kwargs)
    return result, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--k", type=int, default=128, help="number of eigenpairs")
    parser.add_argument("--sources", type=int, default=100, help="sources for the pairwise geodesics")
    parser.add_argument("--frame", type=int, default=0)
    args = parser.parse_args()

    with tempfile.TemporaryDirectory(prefix="meshae-bench-") as cache:
        os.environ["MESHAE_CACHE"] = cache
        from meshae.geometry.geodesics import GeodesicSolver
        from meshae.geometry.laplacian import laplacian
        from meshae.geometry.mesh import Mesh
        from meshae.geometry.spectral import spectral_basis
        from meshae.paths import shared_data_dir

        path = Path(shared_data_dir()) / "gallop/irregular/elephant_gallop.npz"
        with np.load(path, allow_pickle=False) as data:
            mesh = Mesh(data["vertices"][args.frame], data["faces"], name="elephant", source=str(path))

        rows = []
        _, t_laplacian = timed(laplacian, mesh, kind="robust")
        rows.append(("robust Laplacian build", t_laplacian))
        basis, t_cold = timed(spectral_basis, mesh, None, args.k)
        rows.append((f"spectral_basis k={args.k}, cold (build + eigsh + store)", t_cold))
        rows.append((f"  of which eigsh k={args.k} + store (cold - build)", t_cold - t_laplacian))
        cached, t_warm = timed(spectral_basis, mesh, None, args.k)
        rows.append((f"spectral_basis k={args.k}, cached load", t_warm))
        assert np.array_equal(cached.evecs, basis.evecs)
        entry_mib = next(Path(cache).glob("spectral-*.npz")).stat().st_size / 2**20

        solver, t_setup = timed(GeodesicSolver, mesh)
        rows.append(("geodesic solver set-up (heat method, robust)", t_setup))
        _, t_one = timed(solver.distance, 0)
        rows.append(("geodesics, 1 source", t_one))
        sources = np.linspace(0, mesh.n_vertices - 1, args.sources).astype(np.int64)
        _, t_many = timed(solver.pairwise, sources)
        rows.append((f"geodesics, {args.sources} sources (pairwise)", t_many))

    print(f"elephant frame {args.frame}: {mesh.n_vertices} V / {mesh.n_faces} F; "
          f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs; "
          f"cache entry {entry_mib:.1f} MiB; lambda_1 = {basis.evals[1]:.4g}, "
          f"lambda_{args.k - 1} = {basis.evals[-1]:.4g}")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"load average (1 min) at the end: {load:.1f}; process CPU time {time.process_time():.1f} s")
    width = max(len(name) for name, _ in rows)
    print(f"{'step':<{width}}  seconds")
    for name, seconds in rows:
        print(f"{name:<{width}}  {seconds:7.3f}")


if __name__ == "__main__":
    main()
