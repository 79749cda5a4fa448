"""Dropout of a DiffusionNet MLP's ``(1, n, 128)`` hidden features, forward + backward: ours
(``meshae.nn.diffusionnet.UniformDropout``, mask from a uniform draw) beside ``F.dropout``
(torch's ``bernoulli_`` mask), at the horse's and the elephant's vertex counts. Prints; not a test.

    .venv/bin/python benchmarks/bench_dropout.py --threads 2
"""

from __future__ import annotations

import argparse
import time

import torch
from torch.nn import functional as F

from meshae.nn.diffusionnet import UniformDropout


def _milliseconds(function, features, repeats: int) -> float:
    times = []
    for _ in range(repeats + 1):
        began = time.perf_counter()
        function(features).sum().backward()
        times.append(time.perf_counter() - began)
    return 1e3 * min(times[1:])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, nargs="+", default=[8431, 42321])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=10)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    ours = UniformDropout(0.5).train()
    for n in args.n:
        features = torch.randn(1, n, 128, requires_grad=True)
        theirs_ms = _milliseconds(lambda x: F.dropout(x, 0.5, training=True), features, args.repeats)
        ours_ms = _milliseconds(ours, features, args.repeats)
        print(f"n = {n:6d}: F.dropout {theirs_ms:.1f} ms | ours {ours_ms:.1f} ms (forward + backward, {args.threads} threads)")


if __name__ == "__main__":
    main()
