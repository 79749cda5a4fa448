"""The CCLB-AE's distance-matrix loss L2 (§5.3.4) forward + backward: ours (``meshae.nn.losses``:
the compiled pair kernel, the CPU default, and the block-wise torch form, used on CUDA) beside the
direct ``torch.cdist`` form, each in a fresh process so its peak memory is its own. Prints; not a test.

    .venv/bin/python benchmarks/bench_distance_matrix_loss.py --n 8431 20000
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time

import torch


def _cdist_form(target, reconstruction):
    return torch.mean((torch.cdist(target, target) - torch.cdist(reconstruction, reconstruction)) ** 2)


def _measure(variant: str, n: int, threads: int, repeats: int) -> dict:
    from meshae.nn.losses import pairwise_distance_loss

    torch.set_num_threads(threads)
    variants = {"kernel": lambda t, r: pairwise_distance_loss(t, r, use_kernel=True),
                "blocks": lambda t, r: pairwise_distance_loss(t, r, use_kernel=False), "cdist": _cdist_form}
    loss_fn = variants[variant]
    generator = torch.Generator().manual_seed(0)
    target = torch.randn(1, n, 3, generator=generator)
    reconstruction = (target + 0.01 * torch.randn(1, n, 3, generator=generator)).requires_grad_()
    times = []
    for _ in range(repeats + 1):
        began = time.perf_counter()
        loss = loss_fn(target, reconstruction)
        loss.backward()
        times.append(time.perf_counter() - began)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return {"seconds": min(times[1:]), "peak_gib": peak / 2**20, "loss": float(loss)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, nargs="+", default=[8431, 20000])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(_measure(args.child[0], int(args.child[1]), args.threads, args.repeats)))
        return
    for n in args.n:
        row = {}
        for variant in ("cdist", "blocks", "kernel"):
            output = subprocess.run([sys.executable, __file__, "--child", variant, str(n), "--threads",
                                     str(args.threads), "--repeats", str(args.repeats)],
                                    capture_output=True, text=True, check=True).stdout
            row[variant] = json.loads(output.strip().splitlines()[-1])
        cells = " | ".join(f"{name} {row[name]['seconds']:.2f} s, peak RSS {row[name]['peak_gib']:.2f} GiB" for name in row)
        losses = " / ".join(f"{row[name]['loss']:.6e}" for name in row)
        print(f"n = {n:6d}: {cells} | losses {losses}")


if __name__ == "__main__":
    main()
