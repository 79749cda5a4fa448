"""Is a patch model's error the patch decomposition or the data? The SR-level error of the joint
patch PCA for several hr_p beside a PCA of each member's whole SR frames with as many numbers per
shape (hr_p x #patches) and with the table's own latent size, on the training and test frames.
Prints; not a test.

    .venv/bin/python benchmarks/bench_patch_rank.py --table table_8_4_cosma_reduced --dims 5 10 20 40

Both are closed-form, so the numbers bound what a CoSMA with the same code size can reach by
being linear (README, "Our CoSMAs on BEAMS"): a CoSMA's SR error sits near the patch PCA's of its
hr_p (README, "Our CoSMAs on GALLOP").
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from meshae.models import build_model
from meshae.models.baselines.pca import PrincipalBasis
from meshae.run.config import run_config, to_plain
from meshae.run.steps import load_members, train_settings
from meshae.studies.reconstruction import fit_models, reconstruct_model_mesh


def sr_mse(inputs: np.ndarray, outputs: np.ndarray) -> float:
    """Mean over frames and SR vertices of ``|v - v_rec|²`` (the per-shape ``model_mse``)."""
    return float(((outputs - inputs) ** 2).sum(-1).mean())


def patch_pca_errors(members, settings, hr_p: int, level: int) -> dict[tuple[str, str], float]:
    """``{(split, member): SR MSE}`` of the joint patch PCA with ``hr_p`` numbers per patch."""
    models, _ = fit_models(members, lambda s: build_model("patch_pca", s.n_vertices, hr_p, level=level), settings)
    errors = {}
    for member in members:
        for split in ("train", "test"):
            if split == "train" and member.test_only:
                continue
            errors[split, member.name] = sr_mse(*reconstruct_model_mesh(models.joint, member, split, device="cpu"))
    return errors


def whole_shape_pca_error(member, rank: int) -> dict[str, float]:
    """``{split: SR MSE}`` of a PCA of the member's whole SR frames (one per connectivity), the
    project's :class:`PrincipalBasis` (torch's SVD keeps to torch's thread count; numpy's
    OpenBLAS one stalled beside a training job)."""
    frames = {split: member.inputs("semiregular", split) for split in ("train", "test")}
    basis = PrincipalBasis(frames["train"][0].size, rank)
    basis.fit(torch.from_numpy(frames["train"].reshape(len(frames["train"]), -1)), "whole-shape PCA rank")
    errors = {}
    for split, split_frames in frames.items():
        flat = torch.from_numpy(split_frames.reshape(len(split_frames), -1))
        errors[split] = sr_mse(split_frames, basis.expand(basis.project(flat)).numpy().reshape(split_frames.shape))
    return errors


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--table", required=True)
    parser.add_argument("--model", default="patch_pca", help="a patch model of the table's plan (its data config)")
    parser.add_argument("--dims", type=int, nargs="*", default=[5, 10, 20, 40], help="hr_p values (none: only the whole-shape PCA)")
    parser.add_argument("--results", default="results")
    args = parser.parse_args()
    torch.set_num_threads(2)
    cfg = run_config(args.table, args.model, 0, args.results)
    members = load_members(cfg, "semiregular")
    settings = train_settings(to_plain(cfg))
    print(f"{args.table}: SR-level MSE per vertex (x1e-4); members {', '.join(m.name for m in members)}")
    print(f"{'model':28} {'split':6} " + " ".join(f"{m.name[:14]:>14}" for m in members))
    for dim in args.dims:
        errors = patch_pca_errors(members, settings, dim, int(cfg.model.get("level", 4)))
        for split in ("train", "test"):
            cells = [errors.get((split, m.name)) for m in members]
            print(f"{'patch PCA hr_p=' + str(dim):28} {split:6} "
                  + " ".join(f"{c * 1e4:14.3f}" if c is not None else f"{'-':>14}" for c in cells))
    n_patches = {m.name: int(m.semiregular.hierarchy.base_faces.shape[0]) for m in members}
    hr_p = int(cfg.model.latent_dim)
    for label, rank_of in ((f"whole-shape PCA, hr={hr_p}*#p", lambda m: hr_p * n_patches[m.name]),
                           (f"whole-shape PCA, hr={cfg.dataset.latent_dim}", lambda m: int(cfg.dataset.latent_dim))):
        rows = {m.name: whole_shape_pca_error(m, rank_of(m)) for m in members if not m.test_only}
        for split in ("train", "test"):
            print(f"{label:28} {split:6} " + " ".join(
                f"{rows[m.name][split] * 1e4:14.3f}" if m.name in rows else f"{'-':>14}" for m in members))


if __name__ == "__main__":
    main()
