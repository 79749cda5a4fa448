"""The floors under a table's reduced runs: RecErr (eq. 8.1), in the table's frame, of the training
mean shape and of PCA with a few components, per connectivity of the table's dataset. A trained
model above the mean shape's error has not yet learned the mean; one between PCA's rows is as good
as that many linear components. Prints; not a test.

    .venv/bin/python benchmarks/bench_linear_floor.py --table table_8_8 --model global_pooling --hr 1 2 4 8 40

The mean shape is PCA's mean (no components), placed at each frame's own centre and scale as PCA
places its output (the normalization of §8.1) — what a model that ignores its code would return.
"""

from __future__ import annotations

import torch

from meshae.models.baselines.pca import PCAAutoencoder
from meshae.run.config import run_argument_parser, run_config
from meshae.run.steps import load_members
from meshae.studies.reconstruction import per_shape_errors


def fitted_pca(frames: torch.Tensor, hr: int) -> PCAAutoencoder:
    model = PCAAutoencoder(frames.shape[1], hr)
    model.fit(frames)
    return model


def mean_shape(frames: torch.Tensor) -> PCAAutoencoder:
    model = fitted_pca(frames, 1)
    model.basis.components.zero_()
    return model


def main() -> None:
    parser = run_argument_parser(__doc__)
    parser.add_argument("--hr", type=int, nargs="+", default=[1, 2, 4, 8])
    args = parser.parse_args()
    torch.set_num_threads(1)
    cfg = run_config(args.table, args.model, args.seed, args.results)
    scale = float(cfg.table.scale)
    for member in load_members(cfg, "irregular"):
        sequence = member.sequence
        frames = torch.from_numpy(sequence.vertices[sequence.indices("train")])
        references = {"mean shape": mean_shape(frames)}
        references.update({f"PCA hr = {hr}": fitted_pca(frames, hr) for hr in args.hr})
        for name, model in references.items():
            errors = per_shape_errors({sequence.name: model}, [member], device="cpu")
            print(f"{sequence.name:10s} {name:12s} RecErr x{scale:g}: {scale * errors.rec_err.mean():9.4g}")


if __name__ == "__main__":
    main()
