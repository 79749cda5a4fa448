"""Does the batch decide how far a CoSMA gets? The same patch visits under two batchings, on
one GALLOP animal: our former batches of ``--frames`` whole frames (hundreds of patches, one pass
per epoch) against the authors' ~100-patch batches with three passes per epoch (one per
rotation, `03_training.py` / `01_training.py` of their repositories). Prints RecErr (eq. 8.1) on
the animal's irregular test meshes and the time of each; not a test.

    .venv/bin/python benchmarks/bench_cosma_batching.py --animal horse --model cosma_spatial --passes 21

Needs GALLOP's SR collection (`snakemake -c2 results/prepare_sr/gallop/index.json`).
"""

from __future__ import annotations

import argparse
import time

from meshae.models import build_model
from meshae.run.config import compose_config
from meshae.run.steps import load_members, model_kwargs, to_plain, train_settings
from meshae.studies.reconstruction import per_shape_errors
from meshae.training import train_model
from meshae.training.bundle import TrainedModels


def run(cfg, member, patches_per_batch, frames_per_batch, epochs, threads, passes=None):
    kwargs = {**model_kwargs(cfg), "patches_per_batch": patches_per_batch}
    model = build_model(cfg.model.arch, None, cfg.model.latent_dim, **kwargs)
    if passes is not None:  # the former setting: one pass per epoch whatever the augmentation
        model.passes_per_epoch = lambda: passes
    model.add_connectivity(member.connectivity("semiregular"))
    plain = to_plain(cfg)
    settings = train_settings({**plain, "train": {**plain["train"], "threads": threads, "progress": False,
                                                  "batch_size": frames_per_batch, "epochs": epochs}})
    began = time.perf_counter()
    result = train_model(model, {member.name: member.inputs("semiregular", "train")}, settings)
    seconds = time.perf_counter() - began
    errors = per_shape_errors(TrainedModels(joint=model), [member], device="cpu")
    return float(errors["rec_err"].mean()), seconds, result.history[-1]["train_loss"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--animal", default="horse")
    parser.add_argument("--model", default="cosma_spatial")
    parser.add_argument("--passes", type=int, default=21, help="passes over the training frames, both settings")
    parser.add_argument("--frames", type=int, default=16, help="frames per batch of the former setting")
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    cfg = compose_config(["dataset=gallop", f"model={args.model}"])
    member = next(m for m in load_members(cfg) if m.name == args.animal)
    n_patches = len(member.semiregular.hierarchy.patch_vertices)
    print(f"{args.model} on the {args.animal}: {n_patches} patches per frame, "
          f"{member.inputs('semiregular', 'train').shape[0]} training frames, {args.passes} passes each")
    former = run(cfg, member, None, args.frames, args.passes, args.threads, passes=1)
    passes = 3 if cfg.model.rotation_augment else 1
    authors = run(cfg, member, 100, args.frames, max(1, args.passes // passes), args.threads)
    print(f"{'batching':42s} {'RecErr':>8s} {'train loss':>11s} {'seconds':>8s}")
    print(f"{f'{args.frames} frames (~{args.frames * n_patches} patches), 1 pass/epoch':42s} "
          f"{former[0]:8.3f} {former[2]:11.3g} {former[1]:8.0f}")
    print(f"{'~100 patches, 3 passes/epoch (authors)':42s} {authors[0]:8.3f} {authors[2]:11.3g} {authors[1]:8.0f}")


if __name__ == "__main__":
    main()
