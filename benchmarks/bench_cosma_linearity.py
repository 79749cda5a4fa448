"""How nonlinear is a trained CoSMA? Its SR-level error on the training and test frames with its
activations, and with every activation replaced by the identity (the linear network with the same
weights), with the RMS of the activations' inputs. Prints; not a test.

    .venv/bin/python benchmarks/bench_cosma_linearity.py --table table_8_2 --model cosma_spectral --seed 0

A ratio near 1 means the network acts as a linear map on its data: the spectral CoSMA's ELU is
linear to first order near 0, and thesis-scale patch inputs keep its pre-activations near 0.01
(README, "Our CoSMAs on GALLOP"). The run must be trained (``<run dir>/model.pt``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from meshae.run.config import run_argument_parser, run_config, run_dir_of
from meshae.run.steps import load_members
from meshae.studies.reconstruction import reconstruct_model_mesh
from meshae.training.bundle import load_model_bundle


def sr_mse(model, members, split: str) -> dict[str, float]:
    """Mean over frames and SR vertices of the squared reconstruction error, per member."""
    errors = {}
    for member in members:
        if split == "train" and member.test_only:
            continue
        inputs, outputs = reconstruct_model_mesh(model, member, split, device="cpu")
        errors[member.name] = float(((outputs - inputs) ** 2).sum(-1).mean())
    return errors


def activation_rms(model, members) -> float:
    """RMS of the inputs of the model's activation over the training frames."""
    squares, count = [], []

    def record(_module, args, _output) -> None:  # returns None: the output stays as it is
        squares.append(float((args[0] ** 2).sum()))
        count.append(args[0].numel())

    hook = model.act.register_forward_hook(record)
    try:
        sr_mse(model, members, "train")
    finally:
        hook.remove()
    return float(np.sqrt(sum(squares) / max(sum(count), 1)))


def main() -> None:
    parser = run_argument_parser(__doc__)
    args = parser.parse_args()
    torch.set_num_threads(2)
    cfg = run_config(args.table, args.model, args.seed, args.results)
    model = load_model_bundle(Path(run_dir_of(cfg)) / "model.pt").joint
    model.eval()
    members = load_members(cfg, model.input_kind)
    print(f"{args.model} seed {args.seed} ({args.table}): activation {type(model.act).__name__}, "
          f"RMS of its inputs on the training frames {activation_rms(model, members):.3g}")
    with torch.no_grad():
        nonlinear = {split: sr_mse(model, members, split) for split in ("train", "test")}
        activation, model.act = model.act, torch.nn.Identity()
        linear = {split: sr_mse(model, members, split) for split in ("train", "test")}
        model.act = activation
    print(f"{'split':6} {'member':16} {'SR MSE, as trained':>20} {'activations -> identity':>24} {'ratio':>7}")
    for split in ("train", "test"):
        for name, error in nonlinear[split].items():
            print(f"{split:6} {name:16} {error:20.4g} {linear[split][name]:24.4g} {linear[split][name] / error:7.3f}")


if __name__ == "__main__":
    main()
