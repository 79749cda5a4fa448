"""Figures of meshes and runs: off-screen mesh rendering (:mod:`meshae.viz.render`) and the
figures a run logs (:mod:`meshae.viz.figures`: loss curves, per-vertex error maps, panels).

Only numpy, matplotlib (Agg, no pyplot state) and Pillow are used: headless, CPU-only, the
same picture on every machine. Functions take plain arrays and data frames and know no file
layout; the run layer (:mod:`meshae.run.steps`) decides where the PNGs go.
"""

from meshae.viz.render import Camera, Frame, camera_for, frame_of, render_mesh, save_png

__all__ = ["Camera", "Frame", "camera_for", "frame_of", "render_mesh", "save_png"]
