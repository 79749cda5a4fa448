"""Is a trained model's test error seed noise or systematic? For several runs on the same test
frames (seeds of one setting, or settings that differ in one thing): each run's RecErr (eq. 8.1)
split into its part common to all frames and the rest (:func:`common_error_split`); for every
two runs the RecErr between their outputs (twice the seed-specific error, if the runs' errors were
independent) and the cosine between their common offsets (the same bias in both — e.g. with
estimated and with true maps — is not what tells them apart); and the split of the mean of their outputs (an ensemble: what averaging over seeds
removes; the rest is shared by all runs — the maps', the data's, the architecture's). Prints; not a test.

    .venv/bin/python benchmarks/bench_seed_ensemble.py table_8_8_fine_maps_reduced:cclb_ae_unsupervised_deformed_maps:0 \\
        table_8_8_fine_maps_reduced:cclb_ae_unsupervised_deformed_maps:1 table_8_8_deformed_maps_reduced:cclb_ae_unsupervised_deformed_maps:2
    .venv/bin/python benchmarks/bench_seed_ensemble.py table_8_8_camel_reduced:cclb_ae_unsupervised_true_maps:0 \
        table_8_8_camel_reduced:cclb_ae_unsupervised_xyz_reverse_maps:0

Each run is ``TABLE:MODEL:SEED``; the runs must be trained, and on the same test frames.
"""

from __future__ import annotations

import argparse
from itertools import combinations

import numpy as np
import torch

from bench_common_error import line as split_line, offset_cosine  # benchmarks/ is first on sys.path
from meshae.geometry.metrics import common_error_split, reconstruction_error
from meshae.run.steps import load_members, load_trained_run
from meshae.studies.reconstruction import reconstruct_irregular


def parse_run(text: str) -> tuple[str, str, int]:
    parts = text.split(":")
    if len(parts) != 3 or not parts[2].isdigit():
        raise argparse.ArgumentTypeError(f"a run is TABLE:MODEL:SEED, got {text!r}")
    return parts[0], parts[1], int(parts[2])


def reconstruct_test_frames(table: str, model_name: str, seed: int, results: str,
                            batch_size: int) -> tuple[str, np.ndarray, np.ndarray, float]:
    """(member name, true test frames, the run's reconstructions, the table's error scale)."""
    cfg, model = load_trained_run(table, model_name, seed, results)
    members = load_members(cfg)
    if len(members) != 1:
        raise ValueError(f"{table}:{model_name}: {len(members)} members; this benchmark takes one-member runs")
    truth = np.asarray(members[0].inputs("irregular", "test"), dtype=np.float64)
    outputs = reconstruct_irregular(model, members[0], "test", batch_size=batch_size, device="cpu")
    return members[0].name, truth, outputs, float(cfg.table.scale)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=parse_run, help="TABLE:MODEL:SEED, at least two")
    parser.add_argument("--results", default="results")
    parser.add_argument("--batch-size", type=int, default=2)
    args = parser.parse_args()
    if len(args.runs) < 2:
        parser.error("give at least two runs")
    torch.set_num_threads(1)
    loaded = [reconstruct_test_frames(*run, args.results, args.batch_size) for run in args.runs]
    name, truth, _, scale = loaded[0]
    for (table, model, seed), (other_name, other_truth, outputs, _) in zip(args.runs, loaded):
        if other_name != name or other_truth.shape != truth.shape or not np.allclose(other_truth, truth):
            raise ValueError(f"{table}:{model}:{seed} is tested on other frames ({other_name}) than the first run ({name})")
        print(split_line(f"{table}:{model}:{seed}", scale, common_error_split(truth, outputs)))
    for (i, first), (j, second) in combinations(enumerate(loaded), 2):
        distance = scale * float(reconstruction_error(first[2], second[2]).mean())
        cosine = offset_cosine((first[2] - truth).mean(axis=0), (second[2] - truth).mean(axis=0))
        print(f"    runs {i} and {j}: RecErr between their outputs {distance:.4g}, cosine of their common offsets "
              + ("undefined (a zero offset)" if cosine is None else f"{cosine:.3f}"))
    ensemble = np.mean([outputs for _, _, outputs, _ in loaded], axis=0)
    print(split_line(f"mean of the {len(loaded)} runs' outputs", scale, common_error_split(truth, ensemble)))


if __name__ == "__main__":
    main()
