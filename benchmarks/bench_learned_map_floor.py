"""Would learned frame maps (the thesis's unsupervised maps, [HAGO23] §4.4; DISCO-AE's stage 1) give
the unsupervised CCLB-AE better training targets than descriptors + ZoomOut? Trains a small deep
functional-map network on a trained run's frames and prints, on the test frames, the targets'
RecErr (eq. 8.1, the table's frame) against the true mesh and the part common to all frames (the
bias that no training averages out, see ``bench_map_target_floor.py``), for the p2p maps

* recovered from the learned functional map by nearest neighbours in the spectral embedding,
* the same refined by ZoomOut to ``k_final`` (how DISCO-AE ends),
* matched directly in the learned feature space (no spectral recovery at all),

beside the run's own maps (descriptors + ZoomOut). Prints; not a test.

    .venv/bin/python benchmarks/bench_learned_map_floor.py --table table_8_8_unsupervised_schedule_reduced --model cclb_ae_unsupervised --steps 400

The network follows the authors' stage 1 (read in DISCO-AE, re-written here): DiffusionNet on the
unit-area xyz (width 128, 4 blocks, dropout, 128 output features), the regularized functional map
of the features on 50 eigenfunctions with the resolvent mask (lambda 100, gamma 0.5), trained with
the bijectivity and orthogonality losses of both directions. It trains on frame <-> template pairs of
the training frames only (the authors use all ordered pairs of all 49 frames for 5 epochs: 11,760
steps; here ``--steps``), Adam 1e-3, beta2 0.99, and is tested on the test frames. The map layer and
losses are :mod:`meshae.nn.fmap`'s.
"""

from __future__ import annotations

import time

import numpy as np
import torch
from scipy.spatial import cKDTree

from meshae.correspondence.maps import fmap_to_p2p, zoomout
from meshae.nn.diffusionnet import DiffusionNet
from meshae.nn.fmap import fmap_structure_loss, regularized_fmap
from meshae.run.config import run_argument_parser
from meshae.run.steps import load_members, load_trained_run


class Shape:
    """A unit-area frame (or the template) with its torch operators and spectral basis."""

    def __init__(self, model, key: str, vertices: np.ndarray, k_fmap: int):
        faces = model._templates[key].faces
        self.ops = model._operators(vertices, faces)
        self.torch_ops = self.ops.to_torch(torch.device("cpu"))
        self.basis = model._shape(key, vertices, self.ops).basis
        self.xyz = torch.as_tensor(vertices, dtype=torch.float32)
        evecs = torch.as_tensor(self.ops.evecs[:, :k_fmap], dtype=torch.float32)
        self.projection = evecs.T * torch.as_tensor(self.ops.mass, dtype=torch.float32)[None]  # Phi^T M
        self.evals = torch.as_tensor(self.ops.evals[:k_fmap], dtype=torch.float32)


def pair_fmaps(net, source: Shape, target: Shape) -> tuple[torch.Tensor, torch.Tensor]:
    features_s, features_t = net(source.xyz, source.torch_ops), net(target.xyz, target.torch_ops)
    a, b = source.projection @ features_s, target.projection @ features_t
    return regularized_fmap(a, b, source.evals, target.evals), regularized_fmap(b, a, target.evals, source.evals)


def offsets(frames_table: np.ndarray, maps: list[np.ndarray]) -> tuple[float, float]:
    """Mean per-frame ``sum_v |V[p2p(v)] - V[v]|^2`` and the part common to all frames."""
    shifts = np.stack([frame[p2p] - frame for frame, p2p in zip(frames_table, maps)])
    return float((shifts ** 2).sum(axis=(1, 2)).mean()), float((shifts.mean(axis=0) ** 2).sum())


def main() -> None:
    parser = run_argument_parser(__doc__)
    parser.add_argument("--steps", type=int, default=400)
    parser.add_argument("--k-fmap", type=int, default=50)
    parser.add_argument("--k-final", type=int, default=100)
    parser.add_argument("--every", type=int, default=1, help="every n-th test frame")
    args = parser.parse_args()
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    cfg, model = load_trained_run(args.table, args.model, args.seed, args.results)
    member = load_members(cfg)[0]
    key, scale = member.name, float(cfg.table.scale)
    template = Shape(model, key, model._templates[key].vertices, args.k_fmap)

    def shapes(split: str, every: int = 1) -> tuple[np.ndarray, list[Shape]]:
        table = np.asarray(member.inputs("irregular", split), dtype=np.float64)[::every]
        normalized, _ = model.normalize(torch.as_tensor(table, dtype=torch.float32), key)
        return table, [Shape(model, key, frame.double().numpy(), args.k_fmap) for frame in normalized]

    _, train = shapes("train")
    net = DiffusionNet(3, 128, C_width=128, N_block=4, dropout=True)
    optimizer = torch.optim.Adam(net.parameters(), lr=1e-3, betas=(0.9, 0.99))
    began, losses = time.perf_counter(), []
    for step in range(args.steps):
        frame = train[rng.integers(len(train))]
        loss = fmap_structure_loss(*pair_fmaps(net, frame, template))
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        losses.append(loss.item())
        if (step + 1) % 50 == 0:
            print(f"step {step + 1}: fmap loss (last 50) {np.mean(losses[-50:]):.4g}, "
                  f"{(time.perf_counter() - began) / (step + 1):.2f} s/step", flush=True)
    net.eval()
    table, test = shapes("test", args.every)
    found = {"learned fmap, spectral NN": [], f"learned fmap + ZoomOut to {args.k_final}": [], "learned features, NN": [],
             "the run's maps (descriptors + ZoomOut)": []}
    with torch.no_grad():
        template_features = net(template.xyz, template.torch_ops).numpy()
        for frame, (vertices, run_p2p) in zip(test, model.frame_maps(torch.as_tensor(table), key)):
            c_ft, _ = pair_fmaps(net, frame, template)
            c_ft = c_ft.double().numpy()
            found["learned fmap, spectral NN"].append(fmap_to_p2p(c_ft, frame.basis, template.basis))
            refined = zoomout(c_ft, frame.basis, template.basis, args.k_final, step=5, samples=None)
            found[f"learned fmap + ZoomOut to {args.k_final}"].append(fmap_to_p2p(refined, frame.basis, template.basis))
            features = net(frame.xyz, frame.torch_ops).numpy()
            found["learned features, NN"].append(cKDTree(features).query(template_features)[1])
            found["the run's maps (descriptors + ZoomOut)"].append(run_p2p)
    print(f"{key} test ({len(test)} frames), {args.steps} training steps, k_fmap {args.k_fmap}; RecErr x{scale:g} of the "
          f"targets Pi V against V, and the part common to all frames:")
    for name, maps in found.items():
        total, common = offsets(table, maps)
        exact = np.mean([np.mean(p2p == np.arange(p2p.shape[0])) for p2p in maps])
        print(f"  {name:42s} {scale * total:8.4g}   common {scale * common:8.4g}   exact vertices {exact:.2f}")


if __name__ == "__main__":
    main()
