"""Seconds per training epoch of the CoMA, Neural3DMM, MeshConv and SubdivNet-AE baselines on GALLOP animals, through the
shared loop (one model per animal, §8.1), printed beside Table 8.10's per-epoch runtimes. Prints;
not a test.

Table 8.10 (Nvidia A100) lists only the thesis's own models, for one joint model on all of GALLOP:
spatial CoSMA 19.2 s, spectral CoSMA 14.1 s, CCLB-AE 9.7 s per epoch; it gives no baseline
runtime. A baseline's GALLOP epoch is the sum of its per-animal epochs (``--animals horse camel
elephant`` prints that sum). A model's ``max_vertices`` (MeshConv: not the elephant, as in the
thesis) skips the larger animals; the line says so.

    .venv/bin/python benchmarks/bench_baselines_epoch.py                      # horse, both models, CPU
    .venv/bin/python benchmarks/bench_baselines_epoch.py --coma-backends sparse pyg --epochs 1
    .venv/bin/python benchmarks/bench_baselines_epoch.py --device cuda --epochs 5

Settings: each model's ``conf/model/<model>.yaml`` (Table 8.1's hr; batch 4, MeshConv the papers' 16 —
the README's figures up to 2026-12-24 were measured at 16),
the dataset's normalization (``conf/dataset/gallop.yaml``); the first epoch (warm-up: allocator,
sparse layouts) is timed apart from the rest. ``cpu s/epoch`` is the process's CPU time: on a
shared machine, wall time well above CPU time / threads means the cores were busy elsewhere.
Needs the shared GALLOP meshes.
"""

from __future__ import annotations

import argparse
import time

import torch

from meshae.datasets.gallop import load_gallop
from meshae.models import build_model, model_class
from meshae.paths import shared_data_dir
from meshae.run.config import compose_config
from meshae.run.steps import model_kwargs, to_plain, train_settings
from meshae.studies.reconstruction import collection_members, normalize_sequences
from meshae.training import train_model

TABLE_8_10 = {"spatial CoSMA": 19.2, "spectral CoSMA": 14.1, "CCLB-AE": 9.7}  # s per GALLOP epoch, A100


def _members(animals, with_sr: bool):
    cfg = compose_config(["dataset=gallop"])
    sequences = load_gallop(shared_data_dir() / "gallop", animals=animals)
    normalization = cfg.dataset.normalization
    semiregular = None
    if with_sr:  # the SubdivNet-AE reads the SR remeshing of the main job (snakemake -c2 table_8_2 prepares it)
        from pathlib import Path

        from meshae.remesh.collection import load_sr_collection

        path = Path(cfg.paths.prepared_sr)
        if not (path / "index.json").exists():
            raise SystemExit(f"{path}: no SR collection of GALLOP; run the main job's prepare_sr first")
        semiregular = load_sr_collection(path)
    return collection_members(normalize_sequences(sequences, mode=normalization.mode, method=normalization.method),
                              semiregular)


def _time_epochs(name: str, member, overrides: list[str], epochs: int, threads: int, device: str) -> dict:
    cfg = compose_config(["dataset=gallop", f"model={name}", *overrides])
    resolved = to_plain(cfg)
    settings = train_settings({**resolved, "train": {**resolved["train"], "threads": threads, "progress": False,
                                                     "device": device, "checkpoint_every": 0}})
    kind = model_class(cfg.model.arch).input_kind
    frames = member.inputs(kind, "train")
    model = build_model(cfg.model.arch, frames.shape[1], cfg.model.latent_dim, **model_kwargs(cfg))
    began = time.perf_counter()
    model.add_connectivity(member.connectivity(kind))
    context = time.perf_counter() - began
    stamps, cpu = [], []

    def stamp(epoch, metrics):
        if torch.cuda.is_available():
            torch.cuda.synchronize()
        stamps.append(time.perf_counter())
        cpu.append(time.process_time())

    settings.epochs = epochs
    began, began_cpu = time.perf_counter(), time.process_time()
    train_model(model, frames, settings, callbacks=[stamp])
    first = stamps[0] - began
    later = len(stamps) > 1
    rest = (stamps[-1] - stamps[0]) / (len(stamps) - 1) if later else first
    rest_cpu = (cpu[-1] - cpu[0]) / (len(cpu) - 1) if later else cpu[0] - began_cpu
    return {"parameters": sum(p.numel() for p in model.parameters()), "frames": len(frames), "context": context,
            "first": first, "epoch": rest, "cpu": rest_cpu, "batch": settings.batch_size,
            "sizes": model.hierarchy.sizes if getattr(model, "hierarchy", None) is not None else f"SR mesh, {frames.shape[1]} V",
            "device": str(next(model.parameters()).device)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--animals", nargs="+", default=["horse"])
    parser.add_argument("--models", nargs="+", default=["coma", "neural3dmm", "meshconv", "subdivnet"])
    parser.add_argument("--coma-backends", nargs="+", default=["sparse"], help="sparse and/or pyg")
    parser.add_argument("--epochs", type=int, default=3, help="timed epochs (the first one reported apart)")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--device", default="cpu")
    args = parser.parse_args()

    members = _members(args.animals, with_sr="subdivnet" in args.models)
    print(f"torch {torch.__version__}, {args.threads} thread(s), device {args.device}"
          + (f" ({torch.cuda.get_device_name()})" if args.device.startswith("cuda") else ""))
    print(f"{'model':22s} {'animal':9s} {'params':>10s} {'frames':>6s} {'batch':>5s} {'context s':>9s} "
          f"{'1st epoch s':>11s} {'s/epoch':>8s} {'cpu s/epoch':>11s}  levels")
    totals: dict[str, float] = {}
    for name in args.models:
        variants = [[f"model.backend={b}"] for b in args.coma_backends] if name == "coma" else [[]]
        for overrides in variants:
            label = name + (f" ({overrides[0].split('=')[1]})" if overrides else "")
            for member in members:
                limit = compose_config([f"model={name}"]).model.get("max_vertices")
                if limit is not None and member.sequence.n_vertices > limit:
                    print(f"{label:22s} {member.name:9s} not run: {member.sequence.n_vertices:,d} vertices > "
                          f"model.max_vertices = {limit:,d}", flush=True)
                    continue
                r = _time_epochs(name, member, overrides, args.epochs, args.threads, args.device)
                totals[label] = totals.get(label, 0.0) + r["epoch"]
                print(f"{label:22s} {member.name:9s} {r['parameters']:>10,d} {r['frames']:>6d} {r['batch']:>5d} "
                      f"{r['context']:>9.2f} {r['first']:>11.2f} {r['epoch']:>8.2f} {r['cpu']:>11.2f}  {r['sizes']}",
                      flush=True)
    if len(members) > 1:
        print("\nper GALLOP epoch (sum over the animals' models):")
        for label, seconds in totals.items():
            print(f"  {label:22s} {seconds:8.2f} s")
    print("\nTable 8.10 (thesis, one joint model on all of GALLOP, Nvidia A100; no baseline runtimes given):")
    for label, seconds in TABLE_8_10.items():
        print(f"  {label:22s} {seconds:8.1f} s")


if __name__ == "__main__":
    main()
