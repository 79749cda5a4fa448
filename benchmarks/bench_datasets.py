"""Timing of the generated datasets: BEAMS (``meshae.datasets.beams.make_beams``, the TRUCK stand-in).

Times the default generation (every component, 32 simulations x 30 time steps), the case whose
speed ``tests/datasets/test_datasets_beams.py`` used to assert (formerly < 5 s CPU; wall-clock
limits do not belong in tests), printed as ``budget``. There is no reference implementation to
run beside it. Reported: wall and CPU seconds (best of ``--repeats``), components, vertices and
frames.

Not a test: run by hand, e.g. ``.venv/bin/python benchmarks/bench_datasets.py``.
"""

from __future__ import annotations

import argparse
import platform
import time


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    from meshae.datasets.beams import make_beams

    print(f"machine: {platform.processor() or platform.machine()}, python {platform.python_version()}")
    best_wall = best_cpu = float("inf")
    for _ in range(max(1, args.repeats)):
        wall, cpu = time.perf_counter(), time.process_time()
        sequences = make_beams()
        best_wall = min(best_wall, time.perf_counter() - wall)
        best_cpu = min(best_cpu, time.process_time() - cpu)
    vertices = sum(s.n_vertices for s in sequences)
    frames = sum(s.n_frames for s in sequences)
    print(f"{'case':28s} {'wall s':>7s} {'cpu s':>7s} {'budget':>11s} {'comp':>5s} {'V':>7s} {'frames':>7s}")
    print(
        f"{'make_beams() defaults':28s} {best_wall:7.2f} {best_cpu:7.2f} {'5 s cpu':>11s} "
        f"{len(sequences):5d} {vertices:7d} {frames:7d}"
    )


if __name__ == "__main__":
    main()
