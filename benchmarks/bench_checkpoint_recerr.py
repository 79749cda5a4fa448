"""Test RecErr (eq. 8.1) of a training run's latest resumable checkpoint while it still trains:
how far a long (thesis-setting) run has come. Prints; not a test.

    .venv/bin/python benchmarks/bench_checkpoint_recerr.py --table table_8_5 --model cclb_ae_syn --seed 0

Reads ``<run dir>/resume/joint.pt`` (joint models; written every ``train.checkpoint_every`` epochs).
"""

from __future__ import annotations

from pathlib import Path

import torch

from meshae.models import build_model
from meshae.run.config import run_argument_parser, run_config, run_dir_of, to_plain
from meshae.run.steps import load_members, model_kwargs, train_settings
from meshae.studies.reconstruction import per_shape_errors
from meshae.training import load_checkpoint
from meshae.training.bundle import TrainedModels


def main() -> None:
    parser = run_argument_parser(__doc__)
    args = parser.parse_args()
    torch.set_num_threads(1)
    cfg = run_config(args.table, args.model, args.seed, args.results)
    checkpoint = Path(run_dir_of(cfg)) / "resume" / "joint.pt"
    payload = load_checkpoint(checkpoint)
    model = build_model(cfg.model.arch, None, cfg.model.latent_dim, **model_kwargs(cfg))
    model.load_state_dict(payload["model"])
    per_shape = per_shape_errors(TrainedModels(joint=model), load_members(cfg), device="cpu")
    scale = float(cfg.table.scale)
    print(f"{args.model} seed {args.seed}, {checkpoint}: epoch {payload['epoch']} of {train_settings(to_plain(cfg)).epochs}, "
          f"train loss {payload['history'][-1]['train_loss']:.4g}, test RecErr x{scale:g}: "
          f"{scale * per_shape['rec_err'].mean():.4g}")


if __name__ == "__main__":
    main()
