"""RecErr (eq. 8.1) of a finished training run on its own training frames beside its test frames:
does a model miss the thesis's number because it does not fit (optimization) or because it does
not generalize (the split)? Prints; not a test.

    .venv/bin/python benchmarks/bench_generalization_gap.py --table cclb_horse_thesis_schedule --model cclb_ae

Reads ``<run dir>/model.pt``; the test column is what the evaluate step reports.
"""

from __future__ import annotations

from pathlib import Path

import torch

from meshae.run.config import run_argument_parser, run_config, run_dir_of
from meshae.run.steps import load_members
from meshae.studies.reconstruction import per_shape_errors
from meshae.training.bundle import load_model_bundle


def main() -> None:
    parser = run_argument_parser(__doc__)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    cfg = run_config(args.table, args.model, args.seed, args.results, args.dataset)
    models = load_model_bundle(Path(run_dir_of(cfg)) / "model.pt", device="cpu")
    kind = next(iter(models.units().values())).input_kind
    members = load_members(cfg, kind)
    scale = float(cfg.table.scale)
    errors = {split: per_shape_errors(models, members, split=split, device="cpu",
                                      batch_size=cfg.model.eval_batch_size)
              for split in ("train", "test")}
    print(f"{args.model} seed {args.seed} on {cfg.dataset.name}: RecErr x{scale:g} per sequence (train / test)")
    means = {split: scale * table.groupby("sequence")["rec_err"].mean() for split, table in errors.items()}
    for sequence, test in means["test"].items():
        train = means["train"][sequence]
        print(f"  {sequence}: {train:.4g} / {test:.4g} (test/train {test / train:.2f}x)")


if __name__ == "__main__":
    main()
