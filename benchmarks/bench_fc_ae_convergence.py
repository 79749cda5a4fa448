"""How far from converged is the FC-AE on a GALLOP animal? Training RecErr along the epochs and
the test RecErr at the end, for several (epochs, lr) settings — the measurement behind the
Table 8.2 FC-AE setting (500 epochs, lr 1e-4).

    .venv/bin/python benchmarks/bench_fc_ae_convergence.py --animal horse
    .venv/bin/python benchmarks/bench_fc_ae_convergence.py --animal horse --settings 100:1e-3 500:1e-4

Needs the shared GALLOP meshes (and `snakemake -c2 results/prepare/gallop/index.json`).
Measured here (2 cores, horse, batch 8, 34 training frames; RecErr in the [-1, 1] frame):
100 ep @ 1e-3: train 81.8 / test 87.7 (15 s); 500 @ 1e-3: 40.5 / 41.4 (161 s);
1500 @ 1e-3: 14.8 / 16.6 (585 s); 500 @ 1e-4: 4.1 / 5.8 (83 s). Predicting the mean training
shape gives 108.7 on the test frames.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from meshae.models import build_model
from meshae.run.config import compose_config
from meshae.run.steps import load_members
from meshae.studies.reconstruction import fit_models, per_shape_errors, summarize
from meshae.training import TrainSettings


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--animal", default="horse", choices=["horse", "camel", "elephant"])
    parser.add_argument("--settings", nargs="+", default=["100:1e-3", "500:1e-3", "500:1e-4"],
                        help="epochs:lr pairs")
    args = parser.parse_args()
    cfg = compose_config(["experiment=table_8_2", "model=fc_ae"])
    (member,) = [m for m in load_members(cfg, "irregular") if m.name == args.animal]
    n = member.sequence.n_vertices
    train, test = member.sequence.frames("train").astype(np.float64), member.sequence.frames("test").astype(np.float64)
    print(f"{args.animal}: mean training shape on the test frames: RecErr {((test - train.mean(0)) ** 2).sum((1, 2)).mean():.1f}")
    print(f"{'epochs':>6} {'lr':>7} {'train RecErr at epoch 10/50/100/250/500/...':<48} {'test':>7} {'s':>6}")
    for setting in args.settings:
        epochs, lr = int(setting.split(":")[0]), float(setting.split(":")[1])
        began = time.perf_counter()
        models, histories = fit_models([member], lambda s: build_model("fc_ae", s.n_vertices, cfg.model.latent_dim),
                                       TrainSettings(epochs=epochs, batch_size=8, lr=lr, progress=False, threads=2))
        test_err = summarize(per_shape_errors(models, [member]))["dataset"]["mean"]
        losses = [h["train_loss"] * n for h in histories[args.animal]]
        marks = " ".join(f"{losses[e - 1]:.1f}" for e in (10, 50, 100, 250, 500, 1000, 1500) if e <= epochs)
        print(f"{epochs:>6} {lr:>7.0e} {marks:<48} {test_err:>7.2f} {time.perf_counter() - began:>6.0f}")


if __name__ == "__main__":
    main()
