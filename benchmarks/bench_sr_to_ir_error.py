"""How an SR model's error grows on the way to the irregular mesh: per test member, the mean
squared error per SR vertex, the same weighted by how many irregular vertices each SR vertex
carries (its column sums in the IR-on-SR barycentric map), and ``n_IR`` times that weighted mean
beside the measured RecErr (eq. (8.1)). Prints; not a test.

    .venv/bin/python benchmarks/bench_sr_to_ir_error.py --table table_8_6_cosma_reduced --models patch_pca cosma_spectral

A weighted/plain ratio above 1 means the error sits where the irregular mesh is dense (README,
"Our CoSMAs on GALLOP": the camel's spectral CoSMA). The runs must be trained (``model.pt``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from meshae.run.config import run_config, run_dir_of
from meshae.run.steps import load_members
from meshae.studies.reconstruction import reconstruct_model_mesh
from meshae.training.bundle import load_model_bundle


def ir_weights(member) -> np.ndarray:
    """Irregular vertices carried per SR vertex: the column sums of the IR-on-SR barycentric map."""
    ir_on_sr = member.semiregular.parametrization.ir_on_sr
    weights = np.zeros(ir_on_sr.n_target_vertices)
    np.add.at(weights, ir_on_sr.corner_vertices.ravel(), ir_on_sr.barycentric.ravel())
    return weights


def member_rows(model, member) -> dict[str, float]:
    inputs, outputs = reconstruct_model_mesh(model, member, "test", device="cpu")
    per_vertex = ((outputs - inputs) ** 2).sum(-1).mean(0)  # mean over test frames, per SR vertex
    ir_frames = member.inputs("irregular", "test")
    rec_err = float(((member.semiregular.to_irregular(outputs) - ir_frames) ** 2).sum(-1).sum(-1).mean())
    weights = ir_weights(member)
    weighted = float(np.sum(weights * per_vertex) / weights.sum())
    return {"sr": float(per_vertex.mean()), "weighted": weighted, "predicted": weighted * weights.sum(), "rec_err": rec_err}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--table", required=True)
    parser.add_argument("--models", nargs="+", required=True)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--results", default="results")
    args = parser.parse_args()
    torch.set_num_threads(1)
    print(f"{'model':16} {'member':10} {'SR MSE':>9} {'IR-weighted':>12} {'ratio':>6} {'n_IR x weighted':>16} {'RecErr':>8}")
    for name in args.models:
        cfg = run_config(args.table, name, args.seed, args.results)
        model = load_model_bundle(Path(run_dir_of(cfg)) / "model.pt").joint
        for member in load_members(cfg, model.input_kind):
            row = member_rows(model, member)
            print(f"{name:16} {member.name:10} {row['sr']:9.3g} {row['weighted']:12.3g} {row['weighted'] / row['sr']:6.2f} "
                  f"{row['predicted']:16.3g} {row['rec_err']:8.3g}")


if __name__ == "__main__":
    main()
