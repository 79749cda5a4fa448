"""Timings of the CoSMA models and their layers (§5.2, Table 5.1). Prints; not a test.

    .venv/bin/python benchmarks/bench_cosma.py [--threads 2 1] [--patches 256] [--repeats 3] [--device cpu]

* forward + backward of the training loss of spatial and spectral CoSMA (``rl = 4``, ``PS = 2``,
  ``hr_p = 10``) on ``--patches`` padded patches, for every convolution backend — patches per
  second (the defaults of :mod:`meshae.nn` are the fastest rows);
* one Chebyshev layer (K = 6, 32 → 16 channels on the 276-node level) forward + backward:
  torch_geometric's ``ChebConv`` on the batch as one graph (the authors' layer) against the
  batched dense / stencil / sparse forms of :class:`meshae.nn.ChebConv` (same weights, same
  outputs — checked here too);
* one hexagonal layer (KS = 2, 16 → 16 on the 276-node level): hexagdly, axial conv2d, gathers;
* building the padding tables of a 120-patch SR mesh (Algorithm 2, once per connectivity).

Timings are the best of ``--repeats`` after one warm-up; on a shared machine they vary with load
(the load average is printed). Every section runs once per ``--threads`` value: on a 2-core
machine that other jobs keep busy, two intra-op threads straggle and one thread can be faster.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
import torch

from meshae.models import ConnectivityInfo, build_model
from meshae.nn import CHEB_BACKENDS, HEX_BACKENDS, ChebConv, HexConv
from meshae.patches import patch_grid, patch_padding
from meshae.remesh.subdivide import subdivide


def best_time(function, repeats: int) -> float:
    function()  # warm-up (caches, allocator)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        if torch.cuda.is_available():
            torch.cuda.synchronize()
        times.append(time.perf_counter() - start)
    return min(times)


def row(label: str, seconds: float, count: int | None = None) -> None:
    rate = f"{count / seconds:10.0f} patches/s" if count else ""
    print(f"{label:<64s} {seconds * 1e3:9.1f} ms  {rate}")


def _sphere_sr(n_patches_per_frame: int):
    """An SR mesh with (about) the requested number of patches: a subdivided octahedron/icosahedron."""
    import trimesh

    base = trimesh.creation.icosphere(subdivisions=0 if n_patches_per_frame <= 20 else 1)
    return subdivide(base.vertices, base.faces, 4)


def bench_models(args, device) -> None:
    sr = _sphere_sr(20)  # 20 patches per frame
    info = ConnectivityInfo("sphere", sr.faces, sr.vertices.astype(np.float32), sr.patch_vertices, 4)
    frames = max(1, args.patches // sr.n_base_faces)
    count = frames * sr.n_base_faces
    rng = np.random.default_rng(0)
    batch = torch.as_tensor(sr.vertices[None] + 0.01 * rng.normal(size=(frames, *sr.vertices.shape)),
                            dtype=torch.float32, device=device)
    print(f"\nmodels: forward + backward of training_loss on {frames} frames x {sr.n_base_faces} patches = {count} patches")
    variants = [("cosma_spatial", {"hex_backend": b}) for b in HEX_BACKENDS]
    variants += [("cosma_spectral", {"cheb_backend": b}) for b in CHEB_BACKENDS if b != "auto"]
    for name, params in variants:
        model = build_model(name, None, 10, **params).to(device)
        model.add_connectivity(info)
        parameters = sum(p.numel() for p in model.parameters())

        def step():
            model.zero_grad(set_to_none=True)
            model.training_loss(batch, "sphere").backward()

        label = f"{name} ({parameters:,} params) {', '.join(f'{k}={v}' for k, v in params.items())}"
        row(label, best_time(step, args.repeats), count)


def bench_cheb_layer(args, device) -> None:
    from torch_geometric.nn import ChebConv as PygChebConv

    grid = patch_grid(4, 2)
    batch, c_in, c_out = args.patches, 32, 16
    print(f"\nChebConv K=6 {c_in}->{c_out} on {grid.n_nodes} nodes, {batch} patches, forward + backward")
    torch.manual_seed(0)
    x = torch.randn(batch, c_in, grid.n_nodes, device=device, requires_grad=True)
    reference = PygChebConv(c_in, c_out, 6).to(device)
    edges = torch.as_tensor(np.concatenate([grid.edges, grid.edges[:, ::-1]]).T.copy(), device=device)
    big_graph = edges.repeat(1, batch) + torch.arange(batch, device=device).repeat_interleave(edges.shape[1]) * grid.n_nodes

    def run_pyg():
        out = reference(x.transpose(1, 2).reshape(-1, c_in), big_graph)
        out.square().sum().backward()
        return out.reshape(batch, grid.n_nodes, c_out).transpose(1, 2)

    row("torch_geometric ChebConv (batch as one graph, edge_index cached)", best_time(run_pyg, args.repeats), batch)
    expected = run_pyg().detach()
    for backend in (b for b in CHEB_BACKENDS if b != "auto"):
        layer = ChebConv(c_in, c_out, 6, grid, backend=backend).to(device)
        layer.load_state_dict(reference.state_dict())

        def run():
            out = layer(x)
            out.square().sum().backward()
            return out

        seconds = best_time(run, args.repeats)
        error = (run().detach() - expected).abs().max().item()
        row(f"meshae ChebConv backend={backend} (max |diff| {error:.1e})", seconds, batch)


def bench_hex_layer(args, device) -> None:
    grid = patch_grid(4, 2)
    batch, channels = args.patches, 16
    print(f"\nHexConv KS=2 {channels}->{channels} on {grid.n_nodes} nodes, {batch} patches, forward + backward")
    torch.manual_seed(0)
    x = torch.randn(batch, channels, grid.n_nodes, device=device, requires_grad=True)
    reference = None
    for backend in HEX_BACKENDS:
        layer = HexConv(channels, channels, 2, grid, backend=backend).to(device)
        if reference is None:
            reference = layer.state_dict()
        layer.load_state_dict(reference)

        def run():
            out = layer(x)
            out.square().sum().backward()
            return out

        row(f"meshae HexConv backend={backend}", best_time(run, args.repeats), batch)


def bench_padding(args) -> None:
    import trimesh

    base = trimesh.creation.icosphere(subdivisions=1)  # 80 faces
    base = base.subdivide_to_size(max_edge=0.5) if len(base.faces) < 120 else base
    sr = subdivide(base.vertices, base.faces, 4)
    print(f"\npadding tables (Algorithm 2) of an SR mesh with {sr.n_base_faces} patches, {sr.n_vertices} vertices")
    start = time.perf_counter()
    tables = patch_padding(sr.patch_vertices + 0, 4, 2)  # + 0: a fresh array, not a cached one
    row(f"patch_padding (K = {tables.index.shape[2]} terms per node)", time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, nargs="+", default=[2, 1])
    parser.add_argument("--patches", type=int, default=256)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--only", choices=["models", "cheb", "hex", "padding"], default=None)
    args = parser.parse_args()
    device = torch.device(args.device)
    if args.only in (None, "padding"):
        bench_padding(args)
    for threads in args.threads:
        torch.set_num_threads(threads)
        load = " ".join(f"{x:.1f}" for x in os.getloadavg())
        print(f"\n=== torch {torch.__version__}, {torch.get_num_threads()} threads, device {device}; best of "
              f"{args.repeats}; load average {load} on {os.cpu_count()} cores")
        if args.only in (None, "hex"):
            bench_hex_layer(args, device)
        if args.only in (None, "cheb"):
            bench_cheb_layer(args, device)
        if args.only in (None, "models"):
            bench_models(args, device)


if __name__ == "__main__":
    main()
