"""Seconds per training epoch of the CoSMAs on a whole SR collection (GALLOP: three animals in
one model), through the shared loop — the figure Table 8.10 reports (14.1 s spectral, 19.2 s
spatial per GALLOP epoch on an A100). Prints; not a test.

    .venv/bin/python benchmarks/bench_cosma_epoch.py --dataset gallop --models cosma_spectral --epochs 1
    .venv/bin/python benchmarks/bench_cosma_epoch.py --dataset syn --threads 1 2

Needs the dataset's SR collection (`snakemake -c2 results/prepare_sr/<dataset>/index.json`).
"""

from __future__ import annotations

import argparse
import time

import torch

from meshae.models import build_model
from meshae.run.config import compose_config
from meshae.run.steps import load_members, model_kwargs, train_settings, to_plain
from meshae.training import train_model


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", default="gallop")
    parser.add_argument("--models", nargs="+", default=["cosma_spectral", "cosma_spatial"])
    parser.add_argument("--epochs", type=int, default=1)
    parser.add_argument("--threads", type=int, nargs="+", default=[2])
    parser.add_argument("--batch-size", type=int, default=16)
    args = parser.parse_args()
    for name in args.models:
        cfg = compose_config([f"dataset={args.dataset}", f"model={name}", f"train.batch_size={args.batch_size}"])
        members = load_members(cfg)
        frames = {m.name: m.inputs("semiregular", "train") for m in members}
        n_patches = sum(len(m.semiregular.hierarchy.patch_vertices) * len(frames[m.name]) for m in members)
        for threads in args.threads:
            model = build_model(cfg.model.arch, None, cfg.model.latent_dim, **model_kwargs(cfg))
            began = time.perf_counter()
            for member in members:
                model.add_connectivity(member.connectivity("semiregular"))
            context = time.perf_counter() - began
            settings = train_settings({**to_plain(cfg), "train": {**to_plain(cfg)["train"], "threads": threads,
                                                                  "progress": False}})
            settings.epochs = args.epochs
            began = time.perf_counter()
            train_model(model, frames, settings)
            seconds = (time.perf_counter() - began) / args.epochs
            visits = n_patches * model.passes_per_epoch()  # one pass per patch rotation
            print(f"{name:15s} {args.dataset}: {threads} thread(s), {n_patches} patches x {model.passes_per_epoch()} "
                  f"passes/epoch, {seconds:.1f} s/epoch ({visits / seconds:.0f} patch visits/s), context {context:.1f} s, "
                  f"device {settings.device}, torch threads {torch.get_num_threads()}")


if __name__ == "__main__":
    main()
