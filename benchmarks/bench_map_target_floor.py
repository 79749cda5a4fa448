"""How far the unsupervised CCLB-AE's training targets lie from the truth: RecErr (eq. 8.1), in the
table's frame, of ``Π V`` — every template vertex placed at the frame vertex its estimated map
(descriptors + ZoomOut, §5.3.3) sends it to — against the true mesh ``V``, vertex by vertex as the
evaluation measures. A model that fitted its p2p loss L1 exactly would score this; the
distance-matrix loss L2 is what may pull it below (§5.3.4). Beside it, the run's own RecErr and
the maps' mean geodesic error. Prints; not a test.

    .venv/bin/python benchmarks/bench_map_target_floor.py --table table_8_8_unsupervised_schedule_reduced --model cclb_ae_unsupervised
    .venv/bin/python benchmarks/bench_map_target_floor.py --table table_8_8_unsupervised_schedule_reduced --model cclb_ae_unsupervised --splits test --every 3 --frames 3 --map init=extrinsic

``--map key=value`` replaces settings of the frame maps (``unsupervised_p2p_map``'s arguments, as
``model.frame_map_params``) to compare other maps than the ones the model trained with. Needs the trained run (its model holds the templates and map settings); the maps come from the
on-disk cache the training filled.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch

from meshae.correspondence.maps import geodesic_map_error
from meshae.run.config import eval_dir_of, run_argument_parser, run_config, run_dir_of
from meshae.run.steps import load_members
from meshae.training.bundle import load_model_bundle


def target_errors(model, member, split: str, every: int = 1, frames: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Per frame of ``split`` (every ``every``-th, the first ``frames`` of those):
    ``sum_v |V[p2p(v)] - V[v]|^2`` in the member's (the table's) frame, and the map's mean
    geodesic error normalized by sqrt(area)."""
    vertices = np.asarray(member.inputs("irregular", split), dtype=np.float64)[::every][:frames]
    faces = np.asarray(member.sequence.faces)
    squared, geodesic = [], []
    for frame, (normalized, p2p) in zip(vertices, model.frame_maps(torch.as_tensor(vertices), member.name)):
        squared.append(float(((frame[p2p] - frame) ** 2).sum()))
        geodesic.append(geodesic_map_error(normalized, faces, p2p, np.arange(frame.shape[0]), n_samples=500))
    return np.asarray(squared), np.asarray(geodesic)


def parse_setting(text: str) -> tuple[str, object]:
    """``key=value`` with the value read as YAML (``k_final=128``, ``refine=false``, ``init=extrinsic``)."""
    import yaml

    key, sep, value = text.partition("=")
    if not sep or not key:
        raise SystemExit(f"--map takes key=value, got {text!r}")
    return key, yaml.safe_load(value)


def main() -> None:
    parser = run_argument_parser(__doc__)
    parser.add_argument("--splits", nargs="+", default=["train", "test"])
    parser.add_argument("--every", type=int, default=1, help="every n-th frame of a split")
    parser.add_argument("--frames", type=int, default=None, help="at most this many frames per split")
    parser.add_argument("--map", nargs="*", default=[], metavar="KEY=VALUE", help="frame-map settings to replace")
    args = parser.parse_args()
    torch.set_num_threads(1)
    cfg = run_config(args.table, args.model, args.seed, args.results)
    model = load_model_bundle(Path(run_dir_of(cfg)) / "model.pt", device="cpu").joint
    model.frame_map_params = {**model.frame_map_params, **dict(map(parse_setting, args.map))}
    summary = Path(eval_dir_of(cfg)) / "summary.json"
    groups = json.loads(summary.read_text())["groups"] if summary.exists() else {}
    scale = float(cfg.table.scale)
    for member in load_members(cfg):
        own = groups.get(member.name, {}).get("mean", float("nan"))
        for split in args.splits:
            squared, geodesic = target_errors(model, member, split, args.every, args.frames)
            print(f"{member.name} {split:5s} ({squared.size} frames): RecErr x{scale:g} of the map targets "
                  f"Pi V against V {scale * squared.mean():.4g} (max {scale * squared.max():.4g}); "
                  f"geodesic map error {geodesic.mean():.4f}; the trained model's test RecErr {own:.4g}"
                  f"{'; maps ' + str(model.frame_map_params) if args.map else ''}")


if __name__ == "__main__":
    main()
