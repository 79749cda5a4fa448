"""How far the unsupervised CCLB-AE's training targets lie from the truth: RecErr (eq. 8.1), in the
table's frame, of ``Π V`` — every template vertex placed at the frame vertex its estimated map
(descriptors + ZoomOut, §5.3.3) sends it to — against the true mesh ``V``, vertex by vertex as the
evaluation measures. A model that fitted its p2p loss L1 exactly would score this; the
distance-matrix loss L2 is what may pull it below (§5.3.4). Beside it, the run's own RecErr,
the maps' mean geodesic error, and the part of the targets' error common to all frames (the mean
offset per vertex: a bias that no averaging over frames, by the model or otherwise, removes). Prints; not a test.

    .venv/bin/python benchmarks/bench_map_target_floor.py --table table_8_8_unsupervised_schedule_reduced --model cclb_ae_unsupervised
    .venv/bin/python benchmarks/bench_map_target_floor.py --table table_8_8_unsupervised_schedule_reduced --model cclb_ae_unsupervised --splits test --every 3 --frames 3 --map init=extrinsic

``--oracle`` adds, on the same frames, two floors of the spectral map recovery itself: the targets
of the p2p map that nearest neighbours in the spectral embedding (:func:`fmap_to_p2p`) recover from
the TRUE functional map at ``k_final``, and of ZoomOut started from the true map at ``k_init``
(the best any initial map, learned ones included, can hand to the same ZoomOut).

    .venv/bin/python benchmarks/bench_map_target_floor.py --table table_8_8_unsupervised_schedule_reduced --model cclb_ae_unsupervised --splits test --every 3 --frames 3 --oracle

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
from meshae.geometry.metrics import common_error_split, reconstruction_error
from meshae.run.config import eval_dir_of, run_argument_parser
from meshae.run.steps import load_members, load_trained_run


def target_errors(model, member, split: str, every: int = 1,
                  frames: int | None = None) -> tuple[np.ndarray, np.ndarray, float]:
    """Per frame of ``split`` (every ``every``-th, the first ``frames`` of those):
    ``sum_v |V[p2p(v)] - V[v]|^2`` in the member's (the table's) frame and the map's mean
    geodesic error normalized by sqrt(area); and the part of the first common to all frames,
    ``sum_v |mean_f (V_f[p2p_f(v)] - V_f[v])|^2`` — a bias no averaging over frames removes."""
    vertices = np.asarray(member.inputs("irregular", split), dtype=np.float64)[::every][:frames]
    faces = np.asarray(member.sequence.faces)
    targets, geodesic = [], []
    for frame, (normalized, p2p) in zip(vertices, model.frame_maps(torch.as_tensor(vertices), member.name)):
        targets.append(frame[p2p])
        geodesic.append(geodesic_map_error(normalized, faces, p2p, np.arange(frame.shape[0]), n_samples=500))
    targets = np.stack(targets)
    _, common, _ = common_error_split(vertices, targets)
    return reconstruction_error(vertices, targets), np.asarray(geodesic), common


def oracle_floors(model, member, split: str, every: int = 1, frames: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Per frame (as :func:`target_errors`): ``sum_v |V[p2p(v)] - V[v]|^2`` for the p2p map recovered
    from the true functional map ``C (k_final, k_final)`` frame -> template, and for ZoomOut to
    ``k_final`` from the true ``C (k_init, k_init)``, in the bases and with the settings of the
    model's frame maps."""
    from meshae.correspondence.collection import DEFAULT_MAP_PARAMS
    from meshae.correspondence.maps import farthest_point_sampling, fmap_to_p2p, p2p_to_fmap, unit_area_basis, zoomout

    params = {**DEFAULT_MAP_PARAMS, **model.frame_map_params}
    k_init, k_final, n_samples = params["k_init"], params["k_final"], params["zoomout_samples"]
    faces = np.asarray(member.sequence.faces)
    template, target = unit_area_basis(model._templates[member.name].vertices, faces, k_final)
    vertices = np.asarray(member.inputs("irregular", split), dtype=np.float64)[::every][:frames]
    identity = np.arange(vertices.shape[1])
    exact, zoomed = [], []
    for frame in vertices:
        normalized, source = unit_area_basis(frame, faces, k_final)
        true_final = p2p_to_fmap(source, target, identity, k_source=k_final, k_target=k_final)
        exact.append(float(((frame[fmap_to_p2p(true_final, source, target)] - frame) ** 2).sum()))
        samples = None if n_samples is None else (farthest_point_sampling(normalized, n_samples),
                                                  farthest_point_sampling(template, n_samples))
        true_init = p2p_to_fmap(source, target, identity, k_source=k_init, k_target=k_init)
        refined = zoomout(true_init, source, target, k_final, step=params["zoomout_step"], samples=samples)
        zoomed.append(float(((frame[fmap_to_p2p(refined, source, target)] - frame) ** 2).sum()))
    return np.asarray(exact), np.asarray(zoomed)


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
    parser.add_argument("--oracle", action="store_true", help="also the floors of the spectral map recovery (true maps)")
    parser.add_argument("--map", nargs="*", default=[], metavar="KEY=VALUE", help="frame-map settings to replace")
    args = parser.parse_args()
    torch.set_num_threads(1)
    cfg, model = load_trained_run(args.table, args.model, args.seed, args.results)
    model.frame_map_params = {**model.frame_map_params, **dict(map(parse_setting, args.map))}
    summary = Path(eval_dir_of(cfg)) / "summary.json"
    groups = json.loads(summary.read_text())["groups"] if summary.exists() else {}
    scale = float(cfg.table.scale)
    for member in load_members(cfg):
        own = groups.get(member.name, {}).get("mean", float("nan"))
        for split in args.splits:
            squared, geodesic, common = target_errors(model, member, split, args.every, args.frames)
            print(f"{member.name} {split:5s} ({squared.size} frames): RecErr x{scale:g} of the map targets "
                  f"Pi V against V {scale * squared.mean():.4g} (max {scale * squared.max():.4g}; common to all "
                  f"frames {scale * common:.4g}); "
                  f"geodesic map error {geodesic.mean():.4f}; the trained model's test RecErr {own:.4g}"
                  f"{'; maps ' + str(model.frame_map_params) if args.map else ''}")
            if args.oracle:
                exact, zoomed = oracle_floors(model, member, split, args.every, args.frames)
                print(f"    from the TRUE functional map: nearest neighbours at k_final {scale * exact.mean():.4g} "
                      f"(per frame {np.array2string(scale * exact, precision=3)}); ZoomOut from the true k_init "
                      f"map {scale * zoomed.mean():.4g} (per frame {np.array2string(scale * zoomed, precision=3)})")


if __name__ == "__main__":
    main()
