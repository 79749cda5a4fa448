"""Schedules of the deformation refinement (:func:`meshae.correspondence.maps.deformation_refined_p2p`)
on a trained Table 8.8 run's horse test frames: the RecErr (eq. 8.1, the table's frame) of the targets
``Pi V`` of each frame -> template map after ZoomOut to ``--k`` and one step at 50 eigenfunctions, against
Smooth Shells' coarse-to-fine smoothing (Eisenberger et al. 2020; with and without re-fitting the
functional map to each step's map) and second steps. Prints; not a test.

    .venv/bin/python benchmarks/bench_deformation_schedule.py --table table_8_8_fine_maps_reduced --model cclb_ae_unsupervised_fine_maps

Each schedule is a list of ``(k_smooth, weight)`` steps, each one nearest-neighbour search in the
spectral embedding joined with the template's positions moved by the current map's displacement
low-passed in ``k_smooth`` eigenfunctions (the package's step, here repeated with the map's own
functional map refitted where asked).
"""

from __future__ import annotations

import numpy as np
import torch

from meshae.correspondence.maps import (deformation_refined_p2p, p2p_to_fmap, unit_area_basis,
                                        unsupervised_p2p_map)
from meshae.run.config import run_argument_parser
from meshae.run.steps import load_members, load_trained_run

SCHEDULES = {
    "one step, 50": ([(50, 1.0)], False),
    "10 -> 25 -> 50": ([(10, 1.0), (25, 1.0), (50, 1.0)], False),
    "10 -> 25 -> 50, map refitted": ([(10, 1.0), (25, 1.0), (50, 1.0)], True),
    "5 -> 10 -> 20 -> 35 -> 50, map refitted": ([(5, 1.0), (10, 1.0), (20, 1.0), (35, 1.0), (50, 1.0)], True),
    "30 -> 50": ([(30, 1.0), (50, 1.0)], False),
    "50 -> 50 (weight 2)": ([(50, 1.0), (50, 2.0)], False),
    "50 -> 50, map refitted": ([(50, 1.0), (50, 1.0)], True),
    "50 -> 75 (weight 1.5)": ([(50, 1.0), (75, 1.5)], False),
    "50 -> 100": ([(50, 1.0), (100, 1.0)], False),
}


def run_schedule(p2p, fmap, source, target, basis_source, basis_target, steps, refit: bool) -> np.ndarray:
    for k_smooth, weight in steps:
        if refit:
            fmap = p2p_to_fmap(basis_source, basis_target, p2p)
        p2p = deformation_refined_p2p(p2p, fmap, source, target, basis_source, basis_target,
                                      k_smooth=min(k_smooth, basis_target.k), weight=weight)
    return p2p


def main() -> None:
    parser = run_argument_parser(__doc__)
    parser.add_argument("--k", type=int, default=100, help="ZoomOut's k_final (samples: 2,000, or 4,000 above 100)")
    parser.add_argument("--every", type=int, default=3)
    parser.add_argument("--frames", type=int, default=3)
    args = parser.parse_args()
    torch.set_num_threads(1)
    cfg, model = load_trained_run(args.table, args.model, args.seed, args.results)
    scale = float(cfg.table.scale)
    errors = {"ZoomOut alone": [], **{name: [] for name in SCHEDULES}}
    for member in load_members(cfg):
        raw = np.asarray(member.inputs("irregular", "test"), dtype=np.float64)[::args.every][:args.frames]
        inputs, _ = model.normalize(torch.as_tensor(raw, dtype=torch.float32), member.name)
        template = model._templates[member.name]
        target, _ = unit_area_basis(template.vertices, template.faces, args.k)
        for frame_raw, frame in zip(raw, inputs.double().numpy()):
            result = unsupervised_p2p_map(frame, template.faces, template.vertices, template.faces, k_final=args.k,
                                          zoomout_samples=2000 if args.k <= 100 else 4000)
            source, _ = unit_area_basis(frame, template.faces, args.k)
            errors["ZoomOut alone"].append(scale * float(((frame_raw[result.p2p] - frame_raw) ** 2).sum()))
            for name, (steps, refit) in SCHEDULES.items():
                p2p = run_schedule(result.p2p, result.fmap, source, target, result.basis_source,
                                   result.basis_target, steps, refit)
                errors[name].append(scale * float(((frame_raw[p2p] - frame_raw) ** 2).sum()))
    print(f"RecErr x{scale:g} of the targets Pi V of {len(errors['ZoomOut alone'])} test frames "
          f"(every {args.every}-th), ZoomOut to k = {args.k}, then:")
    for name, values in errors.items():
        print(f"  {name:42s} {np.mean(values):.3f}   per frame {np.array2string(np.asarray(values), precision=3)}")


if __name__ == "__main__":
    main()
