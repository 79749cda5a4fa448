"""RecErr (eq. 8.1) on the irregular GALLOP meshes of SR models trained on the original authors'
SR frames, beside the thesis's Table 8.6. Prints; not a test.

    .venv/bin/python benchmarks/bench_authors_sr_on_irregular.py --models patch_pca cosma_spectral

The control ``table_8_6_authors_sr_reduced`` trains on the authors' SR frames and measures its
error there (SOURCES.md 1c). To carry its reconstructions to the irregular frames, the irregular
reference pose is projected onto the authors' SR template of that pose (``..._proj2ref_igl.obj``),
the way back Table 7.1 measures for their frames (:func:`meshae.studies.remeshing.reference_sr_errors`),
and the irregular frames are put in the authors' [-1, 1] frame (the files' ``norm_min`` /
``norm_max``, :func:`meshae.studies.remeshing.normalized_frames`), the frame of the thesis's
numbers. For the camel this is exact: its irregular frames are *derived* from these SR frames
through the same projection (SOURCES.md 1d), so its floor (the authors' SR test frames
themselves carried back) is ~1e-11 and its RecErr is the thesis's quantity computed on the
thesis's own SR data. Horse and elephant carry the floor of the authors' remeshing (Table 7.1,
"authors' SR": 0.41 and 6.50). The column "on derived" measures against frames derived from the
authors' SR test frames the way the camel's are, for every animal (floor 0 by construction): for
the horse and the elephant it shows what the camel's derivation takes away.

Our tables normalize each animal by the min / max of its frames (``normalization: sequence``).
For horse and elephant that is the files' frame; the derived camel's frames span 0.9 % less than
the original ones, so our camel RecErr is 1.018x (1.0088 squared) the same error in the
thesis's frame.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from meshae.datasets.gallop import load_gallop, load_gallop_authors_reference_template, load_gallop_semiregular
from meshae.geometry.metrics import reconstruction_error
from meshae.paths import shared_data_dir
from meshae.remesh.parametrize import parametrize, sr_to_ir
from meshae.run.config import run_config, run_dir_of
from meshae.run.steps import load_members
from meshae.studies.reconstruction import reconstruct_model_mesh
from meshae.studies.remeshing import normalized_frames
from meshae.studies.tables import THESIS_MODEL_IDS, load_thesis_numbers, thesis_cell
from meshae.training.bundle import load_model_bundle


def animal_context(root: Path, sequence) -> tuple[np.ndarray, object]:
    """The irregular test frames in the files' [-1, 1] frame, and the parametrization of the
    irregular reference pose on the authors' SR template of it (the way back)."""
    theirs = load_gallop_semiregular(root, [sequence.name])[0]
    reference, sr_template, sr_faces = load_gallop_authors_reference_template(root, theirs, sequence.faces)
    truth = normalized_frames(sequence)[np.asarray(sequence.split) == "test"]
    return truth, parametrize(sr_template, sr_faces, reference, sequence.faces)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--table", default="table_8_6_authors_sr_reduced")
    parser.add_argument("--models", nargs="+", default=["patch_pca", "cosma_spectral"])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--results", default="results")
    args = parser.parse_args()
    torch.set_num_threads(1)
    root = shared_data_dir() / "gallop"
    irregular = {sequence.name: sequence for sequence in load_gallop(root)}
    numbers, contexts = load_thesis_numbers(), {}
    print(f"{'model':16} {'animal':9} {'floor':>8} {'RecErr on IR':>13} {'on derived':>11} {'SR MSE x1e-4':>13} {'thesis 8.6':>12}")
    for name in args.models:
        cfg = run_config(args.table, name, args.seed, args.results)
        model = load_model_bundle(Path(run_dir_of(cfg)) / "model.pt").joint
        for member in load_members(cfg, model.input_kind):
            animal = member.name.removesuffix("_sr4")
            if animal not in contexts:
                contexts[animal] = animal_context(root, irregular[animal])
            truth, back = contexts[animal]
            inputs, outputs = reconstruct_model_mesh(model, member, "test", device="cpu")
            if len(inputs) != len(truth):
                raise ValueError(f"{animal}: {len(inputs)} SR but {len(truth)} irregular test frames")
            derived = sr_to_ir(back, inputs.astype(np.float64))
            carried = sr_to_ir(back, outputs.astype(np.float64))
            floor = float(np.mean(reconstruction_error(truth, derived)))
            rec_err = float(np.mean(reconstruction_error(truth, carried)))
            on_derived = float(np.mean(reconstruction_error(derived, carried)))
            sr_mse = float(((outputs - inputs) ** 2).sum(-1).mean()) * 1e4
            thesis = thesis_cell(numbers, "8.6", animal, THESIS_MODEL_IDS.get(name, name))
            print(f"{name:16} {animal:9} {floor:8.3g} {rec_err:13.3g} {on_derived:11.3g} {sr_mse:13.3g} {thesis:>12}")

if __name__ == "__main__":
    main()
