"""Off-screen, CPU-only rendering of triangle meshes to RGBA images: a vectorized numpy z-buffer.

Why a rasterizer of our own rather than VTK (pyvista) or matplotlib's ``mplot3d``: the figures
of a run are made inside training and evaluation jobs on headless 2-core machines, so the
renderer must need no display, no OpenGL and no extra 600 MB of wheels, and must give the same
picture on every machine. ``mplot3d`` is as fast but sorts whole faces (painter's algorithm:
wrong occlusion where faces interleave, visible seams between the triangles) and has no smooth
shading; pyvista is as fast once warm and looks alike, at the price of those wheels and an
OpenGL context. This z-buffer resolves visibility per pixel and draws the 84,638-face GALLOP
elephant at 800 x 600 with 2 x 2 supersampling in 0.4–1 s (``benchmarks/bench_render.py``).

What it draws (:func:`render_mesh`):

* **Visibility** per pixel by a depth buffer; faces are rasterized in chunks of candidate
  pixels (each face's bounding box, barycentric inside test), all in numpy, no per-face loop.
* **Colour** from a per-vertex scalar field through a matplotlib colour map — interpolated
  across each face (``interpolation="linear"``: smooth error maps) or taken from the nearest
  vertex (``"nearest"``: labels stay labels) — or one plain colour.
* **Shading**: Lambert diffuse + ambient + a small specular highlight from a light fixed to the
  camera; normals interpolated from area-weighted vertex normals (``shading="smooth"``) or per
  face (``"flat"``); two-sided, so open surfaces (SYN, BEAMS) are lit from either side.
* **Antialiasing** by supersampling (``supersample`` x ``supersample`` samples per pixel).

Cameras are orthographic, given as plain arguments (:class:`Camera`: view direction, up
vector, zoom) with a default per dataset (:func:`camera_for`): GALLOP's animals from the side,
BEAMS from above, SYN oblique. Several meshes drawn with one :class:`Frame`
(:func:`frame_of`) share scale and centre, so a ground truth and its reconstruction line up.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from meshae.utils.atomic import atomic_path

__all__ = [
    "Camera",
    "Frame",
    "DATASET_CAMERAS",
    "camera_for",
    "frame_of",
    "color_map_norm",
    "render_mesh",
    "save_png",
    "SHADINGS",
]

SHADINGS = ("smooth", "flat", "none")
_CANDIDATES_PER_CHUNK = 1 << 22  # candidate pixels rasterized at once (~150 MB of temporaries)


@dataclass(frozen=True)
class Camera:
    """An orthographic camera, in the mesh's own coordinates.

    Attributes:
        direction: from the mesh towards the camera (need not be unit length).
        up: the world direction shown upwards in the image (made orthogonal to ``direction``).
        zoom: magnification of the framed bounds (1: the meshes fill the image up to a margin).
        light: light direction in camera coordinates ``(right, up, towards the viewer)``.
    """

    direction: tuple[float, float, float] = (1.0, 1.0, 1.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    zoom: float = 1.0
    light: tuple[float, float, float] = (-0.35, 0.45, 1.0)

    def basis(self) -> np.ndarray:
        """Rows ``right, up, towards viewer`` (orthonormal): world → camera coordinates."""
        towards = _unit(np.asarray(self.direction, dtype=np.float64), "camera direction")
        up = np.asarray(self.up, dtype=np.float64)
        right = np.cross(up, towards)
        if np.linalg.norm(right) < 1e-9:
            raise ValueError(f"camera up {self.up} is parallel to the view direction {self.direction}")
        right = _unit(right, "camera right")
        return np.stack([right, np.cross(towards, right), towards])


DATASET_CAMERAS: dict[str, Camera] = {
    # GALLOP (y up, the animals run along z): from the side, looking along -x.
    "gallop": Camera(direction=(1.0, 0.0, 0.0), up=(0.0, 1.0, 0.0)),
    # BEAMS (the car front in the x-y plane, thin in z): from above, forward (+x) to the right,
    # tilted a little towards -y so that the walls and their folds show.
    "beams": Camera(direction=(0.0, -0.35, 1.0), up=(0.0, 1.0, 0.0)),
    # SYN (a bent triangle over the x-y plane, bent in z): oblique, so the bend shows.
    "syn": Camera(direction=(0.6, -1.0, 0.9), up=(0.0, 0.0, 1.0)),
    # FAUST / SCAPE humans (y up, facing +z): from the front.
    "faust": Camera(direction=(0.0, 0.0, 1.0), up=(0.0, 1.0, 0.0)),
    "scape": Camera(direction=(0.0, 0.0, 1.0), up=(0.0, 1.0, 0.0)),
}
_DEFAULT_CAMERA = Camera()


def camera_for(dataset: str | None) -> Camera:
    """The default camera of a dataset name or loader (``gallop_no_elephant`` → GALLOP's,
    ``syn_tiny`` → SYN's: the longest registered name it starts with); an oblique view otherwise."""
    name = (dataset or "").lower()
    matches = [key for key in DATASET_CAMERAS if name.startswith(key)]
    return DATASET_CAMERAS[max(matches, key=len)] if matches else _DEFAULT_CAMERA


@dataclass(frozen=True)
class Frame:
    """The part of the camera plane an image shows: centre and half extents in camera
    coordinates (right, up), plus the image aspect it was made for."""

    center: tuple[float, float]
    half_width: float
    half_height: float


def frame_of(vertex_sets: Sequence[np.ndarray] | np.ndarray, camera: Camera, size: tuple[int, int],
             margin: float = 0.05) -> Frame:
    """The frame that shows every vertex of ``vertex_sets`` at the aspect of ``size = (width,
    height)`` with ``margin`` (a fraction of the extent) around, shrunk by ``camera.zoom``."""
    sets = [vertex_sets] if isinstance(vertex_sets, np.ndarray) else list(vertex_sets)
    basis = camera.basis()
    projected = np.concatenate([np.asarray(v, dtype=np.float64).reshape(-1, 3) @ basis[:2].T for v in sets])
    low, high = projected.min(axis=0), projected.max(axis=0)
    center = (low + high) / 2
    half = np.maximum((high - low) / 2 * (1 + 2 * margin), 1e-9)
    width, height = size
    aspect = width / height
    half_width = max(half[0], half[1] * aspect) / camera.zoom
    return Frame((float(center[0]), float(center[1])), float(half_width), float(half_width / aspect))


def color_map_norm(values: np.ndarray | Sequence[np.ndarray] | None, vmin: float | None = None,
                   vmax: float | None = None) -> tuple[float, float]:
    """``(vmin, vmax)`` of a colour scale: the given bounds, else the finite range of ``values``
    (one array or several sharing a colour bar); a constant field gets a unit-wide range."""
    finite = np.concatenate([np.ravel(np.asarray(v, dtype=np.float64)) for v in
                             ([values] if isinstance(values, np.ndarray) else (values or []))] or [np.zeros(0)])
    finite = finite[np.isfinite(finite)]
    low = float(finite.min()) if vmin is None and finite.size else (0.0 if vmin is None else float(vmin))
    high = float(finite.max()) if vmax is None and finite.size else (1.0 if vmax is None else float(vmax))
    if not high > low:
        low, high = low - 0.5, low + 0.5
    return low, high


def render_mesh(
    vertices: np.ndarray,
    faces: np.ndarray,
    values: np.ndarray | None = None,
    *,
    camera: Camera | None = None,
    size: tuple[int, int] = (640, 480),
    frame: Frame | None = None,
    cmap: str = "viridis",
    vmin: float | None = None,
    vmax: float | None = None,
    color: tuple[float, float, float] = (0.78, 0.78, 0.80),
    interpolation: str = "linear",
    shading: str = "smooth",
    supersample: int = 2,
    background: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 0.0),
    ambient: float | None = None,
) -> np.ndarray:
    """An RGBA image ``(height, width, 4)`` uint8 of the mesh, coloured by ``values``.

    Args:
        vertices: ``(n, 3)`` positions.
        faces: ``(m, 3)`` vertex indices (consistently oriented, for smooth normals).
        values: per-vertex scalars ``(n,)`` mapped through ``cmap`` over ``[vmin, vmax]``
            (default: their range, :func:`color_map_norm`); None draws the mesh in ``color``.
        camera: the view; default oblique (:func:`camera_for` gives a dataset's).
        size: ``(width, height)`` in pixels.
        frame: what part of the camera plane to show (:func:`frame_of`; default: this mesh).
        interpolation: ``"linear"`` (values interpolated across faces) or ``"nearest"``
            (each pixel takes the value of the face's nearest vertex: for labels).
        shading: ``"smooth"`` (interpolated vertex normals), ``"flat"`` (face normals) or
            ``"none"`` (unlit: each pixel shows exactly its colour-map colour).
        supersample: samples per pixel along each axis (antialiasing); 1 turns it off.
        background: RGBA where no mesh is; alpha 0 gives a transparent PNG.
        ambient: the unlit share of the brightness, the rest is diffuse light. Default 0.32 for
            a plain mesh (shape reads best) and 0.6 with ``values`` (the colours stay readable:
            a shadow is not taken for the dark end of the colour map).
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise ValueError(f"vertices must be (n, 3), got {vertices.shape}")
    if faces.ndim != 2 or faces.shape[1] != 3 or (faces.size and (faces.min() < 0 or faces.max() >= len(vertices))):
        raise ValueError(f"faces must be (m, 3) indices into {len(vertices)} vertices")
    if interpolation not in ("linear", "nearest"):
        raise ValueError(f"interpolation must be 'linear' or 'nearest', got {interpolation!r}")
    if shading not in SHADINGS:
        raise ValueError(f"shading must be one of {SHADINGS}, got {shading!r}")
    if values is not None:
        values = np.asarray(values, dtype=np.float64).reshape(-1)
        if values.shape[0] != vertices.shape[0]:
            raise ValueError(f"values must hold one scalar per vertex ({vertices.shape[0]}), got {values.shape[0]}")
    camera = camera or _DEFAULT_CAMERA
    ambient = (0.32 if values is None else 0.6) if ambient is None else float(ambient)
    if not 0.0 <= ambient <= 1.0:
        raise ValueError(f"ambient must lie in [0, 1], got {ambient}")
    width, height = int(size[0]), int(size[1])
    if width < 1 or height < 1 or supersample < 1:
        raise ValueError(f"size {size} and supersample {supersample} must be positive")
    frame = frame or frame_of(vertices, camera, (width, height))

    basis = camera.basis()
    view = vertices @ basis.T  # camera coordinates: right, up, towards the viewer
    s = int(supersample)
    big_w, big_h = width * s, height * s
    pixels = np.empty((len(vertices), 2))
    pixels[:, 0] = (view[:, 0] - frame.center[0]) / frame.half_width * (big_w / 2) + big_w / 2
    pixels[:, 1] = big_h / 2 - (view[:, 1] - frame.center[1]) / frame.half_height * (big_h / 2)
    face_of_pixel, weights = _rasterize(pixels, view[:, 2], faces, big_w, big_h)

    covered = np.flatnonzero(face_of_pixel >= 0)
    rgb = np.zeros((big_h * big_w, 3))
    if covered.size:
        rgb[covered] = _shade(view, faces, values, face_of_pixel[covered], weights[covered], camera, cmap,
                              color_map_norm(values, vmin, vmax) if values is not None else (0.0, 1.0),
                              np.asarray(color, dtype=np.float64), interpolation, shading, ambient)
    alpha = np.zeros(big_h * big_w)
    alpha[covered] = 1.0
    # box filter of the supersamples, colours premultiplied by coverage
    rgb = rgb.reshape(height, s, width, s, 3).mean(axis=(1, 3))
    alpha = alpha.reshape(height, s, width, s).mean(axis=(1, 3))
    bg = np.asarray(background, dtype=np.float64)
    out_alpha = alpha + bg[3] * (1 - alpha)
    composite = rgb + bg[:3] * (bg[3] * (1 - alpha))[..., None]
    out_rgb = np.where(out_alpha[..., None] > 0, composite / np.maximum(out_alpha, 1e-12)[..., None], bg[:3])
    image = np.concatenate([out_rgb, out_alpha[..., None]], axis=-1)
    return np.clip(np.round(image * 255), 0, 255).astype(np.uint8)


def _unit(vector: np.ndarray, what: str) -> np.ndarray:
    norm = np.linalg.norm(vector)
    if not norm > 0:
        raise ValueError(f"{what} must be non-zero, got {vector}")
    return vector / norm


def _rasterize(pixels: np.ndarray, depth: np.ndarray, faces: np.ndarray, width: int, height: int):
    """Per pixel (row-major, ``height * width``): the front-most face (-1 where none) and the
    barycentric weights ``(w1, w2)`` of its 2nd and 3rd vertex at the pixel centre."""
    face_of_pixel = np.full(width * height, -1, dtype=np.int64)
    weights = np.zeros((width * height, 2))
    nearest = np.full(width * height, -np.inf)
    if faces.size == 0:
        return face_of_pixel, weights
    corners = pixels[faces]  # (m, 3, 2)
    x0, y0 = corners[:, 0, 0], corners[:, 0, 1]
    e1 = corners[:, 1] - corners[:, 0]
    e2 = corners[:, 2] - corners[:, 0]
    det = e1[:, 0] * e2[:, 1] - e2[:, 0] * e1[:, 1]
    # pixel (i, j) has its centre at (i + 0.5, j + 0.5): the centres inside each face's bounding box
    col_lo = np.clip(np.ceil(corners[..., 0].min(axis=1) - 0.5), 0, width).astype(np.int64)
    col_hi = np.clip(np.floor(corners[..., 0].max(axis=1) - 0.5), -1, width - 1).astype(np.int64)
    row_lo = np.clip(np.ceil(corners[..., 1].min(axis=1) - 0.5), 0, height).astype(np.int64)
    row_hi = np.clip(np.floor(corners[..., 1].max(axis=1) - 0.5), -1, height - 1).astype(np.int64)
    box_w = np.maximum(col_hi - col_lo + 1, 0)
    box_h = np.maximum(row_hi - row_lo + 1, 0)
    counts = np.where(np.abs(det) > 1e-12, box_w * box_h, 0)
    drawn = np.flatnonzero(counts)
    if drawn.size == 0:
        return face_of_pixel, weights
    ends = np.cumsum(counts[drawn])
    # split the drawn faces into chunks of about _CANDIDATES_PER_CHUNK candidate pixels
    cuts = np.searchsorted(ends, np.arange(_CANDIDATES_PER_CHUNK, ends[-1], _CANDIDATES_PER_CHUNK), side="right")
    z = depth[faces]
    for chunk in np.split(drawn, np.unique(cuts)):
        if chunk.size == 0:
            continue
        n = counts[chunk]
        face = np.repeat(chunk, n)
        offset = np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)
        col = col_lo[face] + offset % box_w[face]
        row = row_lo[face] + offset // box_w[face]
        dx = col + 0.5 - x0[face]
        dy = row + 0.5 - y0[face]
        w1 = (dx * e2[face, 1] - e2[face, 0] * dy) / det[face]
        w2 = (e1[face, 0] * dy - dx * e1[face, 1]) / det[face]
        inside = (w1 >= -1e-9) & (w2 >= -1e-9) & (w1 + w2 <= 1 + 1e-9)
        face, w1, w2 = face[inside], w1[inside], w2[inside]
        pixel = row[inside] * width + col[inside]
        frag_depth = (1 - w1 - w2) * z[face, 0] + w1 * z[face, 1] + w2 * z[face, 2]
        # depth test: raise the buffer to the front-most depth, then write the fragments that hold it
        # (of fragments tied in depth — a shared edge — any one is right)
        np.maximum.at(nearest, pixel, frag_depth)
        front = frag_depth == nearest[pixel]
        pixel = pixel[front]
        face_of_pixel[pixel] = face[front]
        weights[pixel, 0], weights[pixel, 1] = w1[front], w2[front]
    return face_of_pixel, weights


def _vertex_normals(view: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit face normals and area-weighted unit vertex normals (camera coordinates)."""
    cross = np.cross(view[faces[:, 1]] - view[faces[:, 0]], view[faces[:, 2]] - view[faces[:, 0]])
    flat_index = faces.reshape(-1)
    vertex = np.stack([np.bincount(flat_index, weights=np.repeat(cross[:, k], 3), minlength=len(view))
                       for k in range(3)], axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        face_unit = np.nan_to_num(cross / np.linalg.norm(cross, axis=1, keepdims=True))
        vertex_unit = np.nan_to_num(vertex / np.linalg.norm(vertex, axis=1, keepdims=True))
    return face_unit, vertex_unit


def _shade(view, faces, values, face, w12, camera: Camera, cmap: str, norm: tuple[float, float],
           color: np.ndarray, interpolation: str, shading: str, ambient: float) -> np.ndarray:
    """Lit RGB of the covered pixels (their face and barycentric weights)."""
    from matplotlib import colormaps

    weights = np.column_stack([1 - w12[:, 0] - w12[:, 1], w12[:, 0], w12[:, 1]])
    corner_ids = faces[face]  # (p, 3)
    if values is None:
        base = np.broadcast_to(color, (len(face), 3))
    else:
        if interpolation == "linear":
            corner_values = values[corner_ids]
            # a convex combination: clipping to the corners' range only removes rounding, so that
            # a constant field stays exactly constant (no flicker across a colour-map bin edge)
            sample = np.clip(np.einsum("pk,pk->p", weights, corner_values),
                             corner_values.min(axis=1), corner_values.max(axis=1))
        else:
            sample = values[corner_ids[np.arange(len(face)), weights.argmax(axis=1)]]
        low, high = norm
        base = colormaps[cmap]((sample - low) / (high - low))[:, :3]
    if shading == "none":
        return np.array(base)
    face_normals, vertex_normals = _vertex_normals(view, faces)
    if shading == "smooth":
        normal = np.einsum("pk,pkd->pd", weights, vertex_normals[corner_ids])
        length = np.linalg.norm(normal, axis=1, keepdims=True)
        normal = np.where(length > 1e-12, normal / np.maximum(length, 1e-12), face_normals[face])
    else:
        normal = face_normals[face]
    normal *= np.where(normal[:, 2:3] < 0, -1.0, 1.0)  # two-sided: the side facing the viewer
    light = _unit(np.asarray(camera.light, dtype=np.float64), "light direction")
    halfway = _unit(light + np.array([0.0, 0.0, 1.0]), "halfway vector")
    diffuse = np.clip(normal @ light, 0, None)
    specular = np.clip(normal @ halfway, 0, None) ** 40
    lit = base * (ambient + (1 - ambient) * diffuse)[:, None] + 0.12 * (1 - ambient) / 0.68 * specular[:, None]
    return np.clip(lit, 0.0, 1.0)


def save_png(image: np.ndarray, path: str | Path) -> Path:
    """Write an RGBA/RGB uint8 image as PNG, atomically (temp file + rename)."""
    from PIL import Image

    with atomic_path(path) as tmp:
        Image.fromarray(np.asarray(image, dtype=np.uint8)).save(tmp, format="PNG")
    return Path(path)
