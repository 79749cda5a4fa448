"""Progress of a remeshing as log lines (a Snakemake remesh job logs to a file: no tqdm bars).

Lines that only report progress carry the trailing marker ``# progress-only``. The remeshing's
code version (:func:`meshae.remesh.pipeline.code_version`, part of every remeshing's cache key
and of the remesh jobs' Snakemake params) hashes its modules without those lines
(:class:`Unlogged`): saying what a fit does must not re-run every remeshing and what depends
on it. A marked line must be a whole statement of logging only. This module is not hashed.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

__all__ = ["MARKER", "Unlogged", "FitProgress", "log"]

MARKER = b"# progress-only"
log = logging.getLogger("meshae.remesh")


class Unlogged:
    """A source file as the code version reads it: without its ``# progress-only`` lines."""

    def __init__(self, path: Path):
        self.path = Path(path)

    def exists(self) -> bool:
        return self.path.exists()

    def read_bytes(self) -> bytes:
        return b"".join(line for line in self.path.read_bytes().splitlines(keepends=True) if MARKER not in line)


def _duration(seconds: float) -> str:
    seconds = int(round(seconds))
    return f"{seconds // 60}m{seconds % 60:02d}s"


class FitProgress:
    """One fitting stage's log lines: the first step, then every ``every`` seconds, then the end
    (steps done, steps per second, objective, an upper bound of the time left: a plateau stops
    the fit earlier)."""

    def __init__(self, loss: str, n_vertices: int, iterations: int, every: float = 30.0):
        self.label, self.iterations, self.every = f"fit {loss} ({n_vertices} vertices)", iterations, every
        self.began = self.last = time.perf_counter()
        self.first = True

    def __call__(self, step: int, objective: list[float]) -> None:
        now = time.perf_counter()
        if not self.first and now - self.last < self.every:
            return
        if self.first and step < 2:  # the rate after one step
            return
        self.first, self.last = False, now
        rate = (step - 1) / max(now - self.began, 1e-9)
        value = f"{objective[-1]:.4g}" if objective else "-"
        log.info("%s: step %d/%d, objective %s, %.1f steps/s, at most %s left", self.label, step - 1, self.iterations,
                 value, rate, _duration((self.iterations - step + 1) / max(rate, 1e-9)))

    def done(self, steps: int, stop_reason: str, objective: list[float]) -> None:
        seconds = time.perf_counter() - self.began
        value = f"{objective[-1]:.4g}" if objective else "-"
        log.info("%s: stopped after %d steps (%s) in %.1f s, objective %s", self.label, steps, stop_reason, seconds, value)
