"""meshae.viz: the z-buffer renderer and the run figures (loss curve, error maps)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import trimesh
from matplotlib import colormaps
from PIL import Image

from meshae.geometry.metrics import reconstruction_error
from meshae.viz.figures import error_map_figure, loss_curve_figure, median_and_worst, save_figure, vertex_squared_error
from meshae.viz.render import DATASET_CAMERAS, Camera, camera_for, frame_of, render_mesh, save_png

FRONT = Camera(direction=(0.0, 0.0, 1.0), up=(0.0, 1.0, 0.0))  # looking along -z, y up


@pytest.fixture(scope="module")
def sphere():
    mesh = trimesh.creation.icosphere(subdivisions=3)
    return np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64)


def _rgb(name: str, value: float) -> np.ndarray:
    return np.round(np.asarray(colormaps[name](value)[:3]) * 255)


def test_render_size_coverage_and_orientation(sphere):
    vertices, faces = sphere
    image = render_mesh(vertices, faces, vertices[:, 1], camera=FRONT, size=(160, 120), shading="none")
    assert image.shape == (120, 160, 4) and image.dtype == np.uint8
    covered = image[..., 3] > 0
    # a unit sphere framed with a 5% margin at 4:3: a disc of radius 120 / 2 / 1.1 pixels
    expected = np.pi * (60 / 1.1) ** 2 / (160 * 120)
    assert covered.mean() == pytest.approx(expected, rel=0.05)
    rows, cols = np.nonzero(covered)
    assert abs(cols.mean() - 80) < 1 and abs(rows.mean() - 60) < 1  # centred
    opaque = image[..., 3] == 255
    assert len(np.unique(image[opaque][:, :3], axis=0)) > 50  # a colour ramp, not a flat fill
    # y up: the top of the disc shows the top of viridis (yellow), the bottom its bottom (purple)
    top = image[rows.min() + 1][opaque[rows.min() + 1]][:, :3].mean(axis=0)
    bottom = image[rows.max() - 1][opaque[rows.max() - 1]][:, :3].mean(axis=0)
    assert np.abs(top - _rgb("viridis", 1.0)).max() < 20
    assert np.abs(bottom - _rgb("viridis", 0.0)).max() < 20


def test_lit_render_is_shaded_and_background_is_transparent(sphere):
    vertices, faces = sphere
    image = render_mesh(vertices, faces, camera=FRONT, size=(100, 100))
    assert (image[0, 0] == 0).all() or image[0, 0, 3] == 0  # corner: background, alpha 0
    grey = image[image[..., 3] == 255][:, :3].astype(float)
    brightness = grey.mean(axis=1)
    assert brightness.max() - brightness.min() > 60  # lit: bright towards the light, darker away
    opaque_bg = render_mesh(vertices, faces, camera=FRONT, size=(100, 100), background=(1, 1, 1, 1))
    assert (opaque_bg[0, 0] == 255).all()


def test_constant_field_gives_one_colour(sphere):
    vertices, faces = sphere
    image = render_mesh(vertices, faces, np.full(len(vertices), 3.7), camera=FRONT, size=(90, 90), shading="none")
    inside = image[image[..., 3] == 255][:, :3]
    assert inside.shape[0] > 0.5 * 90 * 90
    assert len(np.unique(inside, axis=0)) == 1
    assert (inside[0] == _rgb("viridis", 0.5)).all()  # a constant field sits mid-scale
    rim = image[(image[..., 3] > 0) & (image[..., 3] < 255)][:, :3].astype(int)  # antialiased edge pixels
    assert rim.shape[0] > 0 and np.abs(rim - inside[0]).max() <= 1  # straight colour, not darkened by coverage


def test_depth_test_shows_the_nearer_face_whatever_the_order():
    square = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float)
    near = np.column_stack([square * 0.5, np.full(4, 0.5)])  # z towards the FRONT camera
    far = np.column_stack([square, np.zeros(4)])
    vertices = np.vstack([far, near])
    quad = np.array([[0, 1, 2], [0, 2, 3]])
    values = np.r_[np.zeros(4), np.ones(4)]
    for faces in (np.vstack([quad, quad + 4]), np.vstack([quad + 4, quad])):
        image = render_mesh(vertices, faces, values, camera=FRONT, size=(64, 64), shading="none", supersample=1)
        assert (image[32, 32, :3] == _rgb("viridis", 1.0)).all()  # the near square covers the middle
        assert (image[32, 6, :3] == _rgb("viridis", 0.0)).all()  # the far one shows around it


def test_nearest_interpolation_keeps_labels(sphere):
    vertices, faces = sphere
    labels = (vertices[:, 0] > 0).astype(float)  # two labels
    image = render_mesh(vertices, faces, labels, camera=FRONT, size=(80, 80), shading="none",
                        interpolation="nearest", supersample=1, cmap="tab10", vmin=0, vmax=9)
    colours = {tuple(c) for c in image[image[..., 3] == 255][:, :3]}
    assert colours == {tuple(_rgb("tab10", 0.0)), tuple(_rgb("tab10", 1 / 9))}


def test_shared_frame_keeps_scale_across_meshes(sphere):
    vertices, faces = sphere
    frame = frame_of([vertices, 2 * vertices], FRONT, (100, 100))
    small = render_mesh(vertices, faces, camera=FRONT, size=(100, 100), frame=frame)
    large = render_mesh(2 * vertices, faces, camera=FRONT, size=(100, 100), frame=frame)
    assert (large[..., 3] > 0).mean() == pytest.approx(4 * (small[..., 3] > 0).mean(), rel=0.08)


def test_cameras_per_dataset_and_bad_input(sphere):
    assert camera_for("syn_tiny") == DATASET_CAMERAS["syn"]
    assert camera_for("gallop_no_elephant") == DATASET_CAMERAS["gallop"]
    assert camera_for("beams") == DATASET_CAMERAS["beams"]
    assert camera_for("something else") == Camera()
    vertices, faces = sphere
    with pytest.raises(ValueError, match="parallel"):
        Camera(direction=(0, 1, 0), up=(0, 1, 0)).basis()
    with pytest.raises(ValueError, match="one scalar per vertex"):
        render_mesh(vertices, faces, np.zeros(3))


def test_save_png_roundtrip(sphere, tmp_path):
    vertices, faces = sphere
    path = save_png(render_mesh(vertices, faces, vertices[:, 2], size=(70, 50)), tmp_path / "sphere.png")
    with Image.open(path) as png:
        assert png.size == (70, 50) and png.mode == "RGBA"
    assert [p.name for p in tmp_path.iterdir()] == ["sphere.png"]  # no temporary left behind


def test_loss_curve_figure_is_written(tmp_path):
    joint = [{"train_loss": 1 / e, "train_loss/a": 1.2 / e, "train_loss/b": 0.8 / e} for e in range(1, 21)]
    path = save_figure(loss_curve_figure({"joint": joint}, title="joint"), tmp_path / "loss.png")
    closed_form = save_figure(loss_curve_figure({"joint": [{"train_loss": 0.5}]}), tmp_path / "pca.png")
    for png_path in (path, closed_form):
        with Image.open(png_path) as png:
            pixels = np.asarray(png.convert("RGB"))
        assert pixels.shape == (400, 640, 3)
        assert (pixels.min(axis=2) < 128).mean() > 0.005  # axes, ticks and the curve are drawn
    figure = loss_curve_figure({"joint": joint})
    axes = figure.axes[0]
    assert axes.get_yscale() == "log"  # 20x range of positive losses
    assert {line.get_label() for line in axes.lines} == {"train_loss", "train_loss/a", "train_loss/b"}
    per_sequence = loss_curve_figure({"horse": joint[:5], "camel": joint[:3]})
    assert {line.get_label() for line in per_sequence.axes[0].lines} >= {"horse", "camel"}
    assert len(figure.axes) == 1  # no test error measured: no second axis


def test_loss_curve_figure_draws_the_test_error_on_a_second_axis():
    history = [{"train_loss": 1 / e} for e in range(1, 11)]
    figure = loss_curve_figure({"joint": history}, test_curves={"joint": {"epoch": [5, 10], "test_rec_err": [40.0, 2.0]}})
    assert len(figure.axes) == 2
    right = figure.axes[1]
    (line,) = right.lines
    np.testing.assert_array_equal(line.get_xdata(), [5, 10])
    np.testing.assert_array_equal(line.get_ydata(), [40.0, 2.0])
    assert right.get_yscale() == "log" and right.get_ylabel() == "test RecErr (eq. 8.1)"
    assert "test RecErr (eq. 8.1)" in [text.get_text() for text in figure.axes[0].get_legend().get_texts()]


def test_error_map_figure(sphere, tmp_path):
    vertices, faces = sphere
    reconstruction = vertices * (1 + 0.05 * vertices[:, :1])
    errors = vertex_squared_error(vertices, reconstruction)
    assert errors.sum() == pytest.approx(float(reconstruction_error(vertices, reconstruction)))
    figure = error_map_figure([vertices, vertices], [reconstruction, vertices], faces, camera=camera_for("syn"),
                              labels=["median", "worst"], title="test")
    assert len(figure.axes) == 7  # 2 x 3 panels and the colour bar
    assert figure.axes[2].get_title() == f"error, RecErr = {errors.sum():.4g}"
    path = save_figure(figure, tmp_path / "error_map.png")
    with Image.open(path) as png:
        pixels = np.asarray(png.convert("RGB")).astype(int)
    assert pixels.shape[1] > 1000 and pixels.shape[0] > 300
    saturated = (pixels.max(axis=2) - pixels.min(axis=2)) > 60  # coloured (error) pixels, not grey
    assert saturated.mean() > 0.02


def test_median_and_worst():
    table = pd.DataFrame({"sequence": ["a"] * 4 + ["b"], "frame": [10, 11, 12, 13, 5],
                          "rec_err": [0.4, 0.1, 0.3, 0.2, 1.0]})
    picks = median_and_worst(table)
    assert picks[["sequence", "pick", "frame"]].values.tolist() == [
        ["a", "median", 13], ["a", "worst", 10], ["b", "median", 5], ["b", "worst", 5]]


def test_remeshing_figure_shows_four_panels_and_the_gap_to_the_input(tmp_path):
    import trimesh

    from meshae.viz.figures import remeshing_figure, save_figure
    from meshae.viz.render import camera_for

    fine, coarse, middle = (trimesh.creation.icosphere(subdivisions=k) for k in (3, 0, 1))
    figure = remeshing_figure(fine.vertices, fine.faces, coarse.vertices, coarse.faces, middle.vertices, middle.faces,
                              camera=camera_for("syn"), title="sphere")
    titles = [axis.get_title() for axis in figure.axes if axis.get_title()]
    assert titles[:3] == ["input: 642 V, 1,280 F", "base mesh: 20 faces", "SR mesh: 80 faces"]
    # a level-1 icosphere cuts the chords: the input's vertices lie up to ~0.1 off its surface
    gap = float(titles[3].rsplit(" ", 1)[1])
    assert 0.02 < gap < 0.2
    path = save_figure(figure, tmp_path / "remesh.png")
    assert path.stat().st_size > 20_000


def test_table_bar_figure_draws_ours_and_the_thesis_where_they_exist():
    import pandas as pd

    from meshae.viz.figures import table_bar_figure

    frame = pd.DataFrame({"seeds": [1, 3, 0], "horse": ["0.0691", "5.47 ± 0.27", "not run"],
                          "horse (thesis)": ["–", "–", "1.5 ± 0.05"], "camel": ["0.204", "243 (1 of 3 runs)", "not run"],
                          "camel (thesis)": ["–", "–", "3.7 ± 0.03"]},
                         index=pd.Index(["PCA", "FC-AE", "Spatial CoSMA"], name="model"))
    figure = table_bar_figure(frame, title="t")
    axis = figure.axes[0]
    heights = sorted(round(p.get_height(), 4) for p in axis.patches)
    assert heights == [0.0691, 0.204, 1.5, 3.7, 5.47, 243.0]  # 4 ours + 2 thesis, none for "–" / "not run"
    assert [t.get_text() for t in axis.get_xticklabels()] == ["horse", "camel"]
    assert axis.get_yscale() == "log"
    assert axis.get_ylim()[0] == pytest.approx(0.001)  # a decade below the decade of the smallest bar (0.0691)
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    legend, canvas = figure.legends[0].get_window_extent(renderer), figure.bbox
    assert canvas.x0 <= legend.x0 and legend.x1 <= canvas.x1 and canvas.y0 <= legend.y0  # not cropped
    assert legend.y1 <= axis.get_window_extent(renderer).y0  # below the axes, covering no bar

    long_title = "Fig. 8.13 in a REDUCED setting: RecErr on the GALLOP horse against k2 (hr = k2 · F = 1,040; 6 of 100 epochs)"
    figure = table_bar_figure(frame, title=long_title)
    figure.canvas.draw()
    title = figure.axes[0].title
    box = title.get_window_extent(figure.canvas.get_renderer())
    assert title.get_text().replace("\n", " ") == long_title
    assert figure.bbox.x0 <= box.x0 and box.x1 <= figure.bbox.x1  # wrapped, not cut at the edges


def test_table_bar_figure_tick_labels_of_long_column_names_do_not_collide():
    import pandas as pd

    from meshae.viz.figures import table_bar_figure

    columns = ["horse_from_beams", "camel_from_beams", "elephant_from_beams", "beams"]
    frame = pd.DataFrame({key: value for c in columns for key, value in ((c, ["2.6", "2.9"]), (f"{c} (thesis)", ["–", "1.6"]))},
                         index=pd.Index(["patch PCA", "Spectral CoSMA"], name="model"))
    figure = table_bar_figure(frame)
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    labels = figure.axes[0].get_xticklabels()
    assert [t.get_text().replace("\n", "") for t in labels] == columns  # wrapped, not renamed
    boxes = [t.get_window_extent(renderer) for t in labels]
    assert all(left.x1 < right.x0 for left, right in zip(boxes, boxes[1:])), [(b.x0, b.x1) for b in boxes]
