"""Timings of the mesh renderer (meshae.viz, issue 12: the elephant must render in under 5 s).
Prints; not a test.

    .venv/bin/python benchmarks/bench_render.py [--repeats 3] [--compare] [--out DIR]

* :func:`meshae.viz.render.render_mesh` of the GALLOP elephant (frame 0, 42,321 vertices,
  84,638 faces) coloured by height, side view, 800 x 600, with 2 x 2 supersampling (the
  default) and without;
* :func:`meshae.viz.figures.error_map_figure` of two elephant frames (6 panels of 380 px width,
  the figure an evaluation writes per connectivity) including the PNG encoding;
* ``--compare``: the same 800 x 600 picture with matplotlib's ``mplot3d`` (``Poly3DCollection``,
  painter's algorithm) and, when ``pyvista`` is importable, VTK off-screen (first render of a
  fresh plotter, as a job would do it).

``--out DIR`` keeps the PNGs to look at. Needs the shared data (``MESHAE_SHARED_DATA``).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from meshae.datasets.gallop import load_gallop_npz
from meshae.paths import shared_data_dir
from meshae.viz.figures import error_map_figure, save_figure
from meshae.viz.render import camera_for, render_mesh, save_png

SIZE = (800, 600)


def best_time(function, repeats: int):
    """Best wall time of ``repeats`` calls and the last result."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
    return min(times), result


def render_mplot3d(vertices: np.ndarray, faces: np.ndarray, values: np.ndarray, path: Path) -> None:
    """The elephant with matplotlib's mplot3d, side view, face colours from the vertex values."""
    from matplotlib import colormaps
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    figure = Figure(figsize=(SIZE[0] / 100, SIZE[1] / 100), dpi=100)
    axes = figure.add_subplot(projection="3d")
    face_values = values[faces].mean(axis=1)
    colors = colormaps["viridis"]((face_values - values.min()) / np.ptp(values))
    swapped = vertices[:, [2, 0, 1]]  # mplot3d's z is up
    axes.add_collection3d(Poly3DCollection(swapped[faces], facecolors=colors, edgecolor="none", shade=True))
    for axis, (low, high) in zip("xyz", zip(swapped.min(axis=0), swapped.max(axis=0))):
        getattr(axes, f"set_{axis}lim")(low, high)
    axes.set_box_aspect(np.ptp(swapped, axis=0))
    axes.view_init(elev=0, azim=-90)
    axes.set_axis_off()
    figure.savefig(path)


def render_pyvista(vertices: np.ndarray, faces: np.ndarray, values: np.ndarray, path: Path) -> None:
    """The elephant with pyvista / VTK off-screen, side view, smooth shading, parallel projection."""
    import pyvista

    mesh = pyvista.PolyData(vertices, np.hstack([np.full((len(faces), 1), 3), faces]).ravel())
    plotter = pyvista.Plotter(off_screen=True, window_size=SIZE)
    plotter.add_mesh(mesh, scalars=values, cmap="viridis", smooth_shading=True)
    plotter.camera_position = [(5.0, 0.6, 0.0), (0.0, 0.6, 0.0), (0.0, 1.0, 0.0)]
    plotter.enable_parallel_projection()
    plotter.reset_camera()
    plotter.screenshot(str(path))
    plotter.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--compare", action="store_true", help="also time mplot3d and (if installed) pyvista")
    parser.add_argument("--out", type=Path, default=None, help="folder to keep the PNGs in")
    args = parser.parse_args()

    path = shared_data_dir() / "gallop" / "irregular" / "elephant_gallop.npz"
    if not path.exists():
        raise SystemExit(f"the elephant is not at {path} (set MESHAE_SHARED_DATA)")
    out = args.out or Path(tempfile.mkdtemp(prefix="bench-render-"))
    out.mkdir(parents=True, exist_ok=True)
    elephant = load_gallop_npz(path, "elephant")
    vertices = elephant.vertices[0].astype(np.float64)
    faces = elephant.faces
    height = vertices[:, 1]
    camera = camera_for("gallop")
    print(f"elephant: {len(vertices):,} vertices, {len(faces):,} faces; image {SIZE[0]} x {SIZE[1]}; "
          f"best of {args.repeats}")

    rows = []
    for supersample in (2, 1):
        seconds, image = best_time(lambda: render_mesh(vertices, faces, height, camera=camera, size=SIZE,
                                                       supersample=supersample), args.repeats)
        save_png(image, out / f"meshae_ss{supersample}.png")
        rows.append((f"meshae.viz render_mesh, supersample {supersample}", seconds))
    truths = [elephant.vertices[40].astype(np.float64), elephant.vertices[45].astype(np.float64)]
    reconstructions = [t + 0.01 * np.sin(3 * t[:, [1, 2, 0]]) for t in truths]
    seconds, _ = best_time(lambda: save_figure(error_map_figure(truths, reconstructions, faces, camera=camera,
                                                                labels=["frame 40", "frame 45"]),
                                               out / "error_map.png"), args.repeats)
    rows.append(("meshae.viz error_map_figure, 2 shapes x 3 panels + PNG", seconds))
    if args.compare:
        seconds, _ = best_time(lambda: render_mplot3d(vertices, faces, height, out / "mplot3d.png"), args.repeats)
        rows.append(("matplotlib mplot3d Poly3DCollection + PNG", seconds))
        try:
            import pyvista  # noqa: F401
        except ImportError:
            rows.append(("pyvista (not installed)", float("nan")))
        else:
            seconds, _ = best_time(lambda: render_pyvista(vertices, faces, height, out / "pyvista.png"), args.repeats)
            rows.append(("pyvista/VTK off-screen, fresh plotter + PNG", seconds))
    width = max(len(name) for name, _ in rows)
    for name, seconds in rows:
        print(f"{name:<{width}}  {seconds:7.3f} s")
    print(f"PNGs in {out}")


if __name__ == "__main__":
    main()
