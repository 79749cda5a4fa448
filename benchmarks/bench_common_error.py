"""How much of a trained model's test RecErr (eq. 8.1) is common to all test frames — a per-vertex
bias that more frames cannot average away — and, for the unsupervised CCLB-AE (Table 8.8), whether
that bias lines up with its training targets' ``Π V`` own common offset (the estimated maps'
systematic error, §5.3.3): the cosine between the two mean offset fields, and the share of the
model's common error on the vertices that carry most of the targets'. Two or more runs on the same
test frames (their common offsets' cosine, their mean): ``bench_seed_ensemble.py``. Prints; not a test.

    .venv/bin/python benchmarks/bench_common_error.py --table table_8_8_camel_reduced --model cclb_ae_unsupervised_xyz_reverse_maps
    .venv/bin/python benchmarks/bench_common_error.py --table table_8_8_fine_maps_reduced --model cclb_ae_unsupervised --seed 1

Needs the trained run (and, for the targets, the frame maps in the on-disk cache its training filled).
"""

from __future__ import annotations

import numpy as np
import torch

from meshae.geometry.metrics import common_error_split
from meshae.run.config import run_argument_parser
from meshae.run.steps import load_members, load_trained_run
from meshae.studies.reconstruction import reconstruct_irregular

TOP_SHARES = (0.05, 0.2)


def map_targets(model, frames: np.ndarray, key: str) -> np.ndarray:
    """``Π V`` of every frame: each template vertex at the frame vertex its estimated map sends it to."""
    return np.stack([frame[p2p] for frame, (_, p2p) in zip(frames, model.frame_maps(torch.as_tensor(frames), key))])


def line(label: str, scale: float, split: tuple[float, float, float]) -> str:
    mean, common, varying = (scale * value for value in split)
    return f"{label}: RecErr {mean:.4g} = common to all frames {common:.4g} + varying {varying:.4g}"


def offset_cosine(first: np.ndarray, second: np.ndarray) -> float | None:
    """Cosine of two ``(n, 3)`` offset fields taken as vectors; ``None`` when either is zero."""
    norms = float(np.linalg.norm(first) * np.linalg.norm(second))
    return None if norms == 0.0 else float((first * second).sum() / norms)


def compare_offsets(model_offset: np.ndarray, target_offset: np.ndarray) -> str:
    """Cosine of the two ``(n, 3)`` mean offset fields; the model's common error on the vertices of
    the largest target offsets."""
    cosine = offset_cosine(model_offset, target_offset)
    if cosine is None:
        return "a mean offset field is zero: no cosine or shares to report"
    model_energy, target_energy = (model_offset ** 2).sum(1), (target_offset ** 2).sum(1)
    order = np.argsort(target_energy)[::-1]
    shares = []
    for share in TOP_SHARES:
        top = order[: max(1, int(share * order.size))]
        shares.append(f"the {share:.0%} of vertices with the largest target offset hold "
                      f"{target_energy[top].sum() / target_energy.sum():.2f} of it and "
                      f"{model_energy[top].sum() / model_energy.sum():.2f} of the model's common error")
    return f"cosine(model's common offset, training targets' common offset) {cosine:.3f}; " + "; ".join(shares)


def main() -> None:
    parser = run_argument_parser(__doc__)
    parser.add_argument("--batch-size", type=int, default=2)
    args = parser.parse_args()
    torch.set_num_threads(1)
    cfg, model = load_trained_run(args.table, args.model, args.seed, args.results)
    scale = float(cfg.table.scale)
    for member in load_members(cfg):
        truth = np.asarray(member.inputs("irregular", "test"), dtype=np.float64)
        outputs = reconstruct_irregular(model, member, "test", batch_size=args.batch_size, device="cpu")
        print(line(f"{member.name} model on its {truth.shape[0]} test frames", scale, common_error_split(truth, outputs)))
        if getattr(model, "map_mode", None) != "unsupervised":
            continue
        frames = np.asarray(member.inputs("irregular", "train"), dtype=np.float64)
        targets = map_targets(model, frames, member.name)
        print(line(f"{member.name} training targets Pi V on its {frames.shape[0]} training frames", scale,
                   common_error_split(frames, targets)))
        print("    " + compare_offsets((outputs - truth).mean(axis=0), (targets - frames).mean(axis=0)))


if __name__ == "__main__":
    main()
