"""``meshae-remesh`` on a user's folder, and remeshing of multi-part and open shapes (issue 11, parts 1 and 3).

The test shapes are made here (trimesh): several disjoint open tubes and bent plates, a closed
genus-1 torus, a stack of thin closed boxes close together, thin closed ellipsoidal shells, and
a 3-frame sequence. Run this file as a script to measure the ``default`` config against the
remeshing without fitting on each shape (Table 7.1's RecErr)::

    .venv/bin/python tests/remesh/test_remesh_tool.py [--config default] [--shapes open_parts torus ...]
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh

from meshae.errors import MeshDataError

# --------------------------------------------------------------------------- test shapes


def _grid_faces(nu: int, nv: int, wrap_u: bool = False) -> np.ndarray:
    index = np.arange(nu * nv).reshape(nu, nv)
    faces = []
    for i in range(nu if wrap_u else nu - 1):
        i2 = (i + 1) % nu
        for j in range(nv - 1):
            a, b, c, d = index[i, j], index[i2, j], index[i2, j + 1], index[i, j + 1]
            faces += [[a, b, c], [a, c, d]]
    return np.asarray(faces, dtype=np.int64)


def tube(radius: float, height: float, n_theta: int = 32, n_z: int = 12, center=(0.0, 0.0, 0.0)):
    """An open cylinder (two boundary loops, χ = 0)."""
    theta = np.linspace(0, 2 * np.pi, n_theta, endpoint=False)
    z = np.linspace(-height / 2, height / 2, n_z)
    t, zz = np.meshgrid(theta, z, indexing="ij")
    vertices = np.stack([radius * np.cos(t), radius * np.sin(t), zz], -1).reshape(-1, 3) + center
    return vertices, _grid_faces(n_theta, n_z, wrap_u=True)


def plate(width: float, height: float, nx: int = 16, ny: int = 12, bend: float = 0.3, center=(0.0, 0.0, 0.0)):
    """An open bent rectangle (one boundary loop, χ = 1)."""
    x, y = np.meshgrid(np.linspace(-width / 2, width / 2, nx), np.linspace(-height / 2, height / 2, ny), indexing="ij")
    vertices = np.stack([x, y, bend * (x / width) ** 2 * width], -1).reshape(-1, 3) + center
    return vertices, _grid_faces(nx, ny)


def merge(parts):
    vertices, faces, offset = [], [], 0
    for v, f in parts:
        vertices.append(v)
        faces.append(f + offset)
        offset += len(v)
    return np.concatenate(vertices), np.concatenate(faces)


def open_parts():
    """7 disjoint open parts: 4 tubes and 3 bent plates."""
    parts = [tube(0.2 + 0.05 * k, 1.0 + 0.2 * k, center=(0.8 * k, 0.0, 0.0)) for k in range(4)]
    parts += [plate(0.9, 0.6, bend=0.2 * (k + 1), center=(1.0 * k, 1.5, 0.0)) for k in range(3)]
    return merge(parts)


def torus():
    """A closed genus-1 surface (χ = 0)."""
    mesh = trimesh.creation.torus(major_radius=1.0, minor_radius=0.35, major_sections=48, minor_sections=24)
    return np.asarray(mesh.vertices), np.asarray(mesh.faces)


def thin_boxes(n: int = 8):
    """``n`` thin closed boxes (1 x 0.6 x 0.04) stacked 0.12 apart: thinner than their gaps are wide."""
    box = trimesh.creation.box(extents=(1.0, 0.6, 0.04)).subdivide().subdivide().subdivide()
    return merge([(np.asarray(box.vertices) + [0.0, 0.0, 0.12 * k], np.asarray(box.faces)) for k in range(n)])


def thin_shells(n: int = 6):
    """``n`` thin closed ellipsoids (0.5 x 0.35 x 0.03) stacked 0.1 apart."""
    sphere = trimesh.creation.icosphere(3)
    return merge([(np.asarray(sphere.vertices) * [0.5, 0.35, 0.03] + [0.0, 0.0, 0.1 * k], np.asarray(sphere.faces))
                  for k in range(n)])


SHAPES = {"open_parts": open_parts, "torus": torus, "thin_boxes": thin_boxes, "thin_shells": thin_shells}


def blob_frames(n_frames: int = 3):
    """A deforming closed blob (icosphere stretched differently per frame): one connectivity."""
    sphere = trimesh.creation.icosphere(3)
    return np.asarray(sphere.faces), [np.asarray(sphere.vertices) * [1 + 0.2 * t, 1.0, 1 - 0.1 * t] for t in range(n_frames)]


# --------------------------------------------------------------------------- the tool on a folder


def _export(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    trimesh.Trimesh(vertices, faces, process=False).export(path)


@pytest.fixture(scope="module")
def remeshed_folder(tmp_path_factory):
    from meshae.cli import remesh

    folder = tmp_path_factory.mktemp("user-meshes")
    _export(folder / "parts.obj", *open_parts())
    _export(folder / "ring.ply", *torus())
    _export(folder / "boxes.obj", *thin_boxes(4))
    faces, frames = blob_frames(3)
    for t, vertices in enumerate(frames):
        _export(folder / f"blob_{t}.off", vertices, faces)
    out = tmp_path_factory.mktemp("remeshed")
    # the tiny config (few fitting steps) with 60 base faces keeps this module fast
    remesh([str(folder), "-o", str(out), "--config", "tiny", "--set", "remesh.coarsen.target_faces=60", "--no-cache", "-q"])
    return folder, out


def test_every_input_gets_valid_sr_meshes_and_a_report(remeshed_folder):
    from meshae.datasets.readers import read_mesh
    from meshae.remesh.pipeline import check_surface, load_remeshing
    from meshae.remesh.subdivide import check_semiregular

    _, out = remeshed_folder
    summary = json.loads((out / "summary.json").read_text())
    assert {item["name"]: item["status"] for item in summary["items"]} == {
        "parts": "ok", "ring": "ok", "boxes": "ok", "blob": "ok"}
    assert (out / "summary.md").read_text().count("| ok |") == 4
    for name in ("parts", "ring", "boxes", "blob"):
        result = load_remeshing(out / name / f"{name}.remeshing.npz")
        assert check_semiregular(result.sr) == []
        assert check_surface(result.sr.vertices, result.sr.faces).ok  # no zero-area faces, no NaN normals
        for suffix in ("obj", "ply"):  # the files for other tools hold exactly the SR mesh
            mesh = read_mesh(out / name / f"{name}.sr.{suffix}")
            assert np.array_equal(mesh.faces, result.sr.faces) and np.allclose(mesh.vertices, result.sr.vertices, atol=0)
        report = json.loads((out / name / "report.json").read_text())
        assert report["sr"]["zero_area_faces"] == 0 and report["sr"]["nan_normal_faces"] == 0
        assert report["sr"]["base_faces"] == result.sr.n_base_faces <= 60
        ours, plain = report["errors"]["ours"], report["errors"]["unfitted"]
        assert ours["recerr_mean"] <= plain["recerr_mean"] * (1 + 1e-6) + 1e-20  # never worse than no fitting (up to rounding)
        assert ours["hausdorff_x_vertices"] > 0 and report["timings"]["total"] > 0
        assert "# Remeshing of" in (out / name / "report.md").read_text()


def test_report_gives_the_topology_per_part(remeshed_folder):
    _, out = remeshed_folder
    parts = json.loads((out / "parts" / "report.json").read_text())["topology"]
    assert len(parts["input"]) == 7 and len({row["part"] for row in parts["input"]}) == 7
    assert sorted(row["boundary_loops"] for row in parts["input"]) == [1, 1, 1, 2, 2, 2, 2]
    assert sorted(row["euler"] for row in parts["input"]) == [0, 0, 0, 0, 1, 1, 1]
    assert len(parts["base"]) == 7
    ring = json.loads((out / "ring" / "report.json").read_text())["topology"]
    assert [(r["euler"], r["boundary_loops"]) for r in ring["input"]] == [(0, 0)]
    assert [(r["euler"], r["boundary_loops"]) for r in ring["base"]] == [(0, 0)]  # genus 1 kept


def test_sr_vertices_stay_on_their_own_part(remeshed_folder):
    from meshae.geometry.topology import connected_components
    from meshae.remesh.pipeline import load_remeshing

    _, out = remeshed_folder
    for name, n_parts in (("parts", 7), ("boxes", 4)):
        result = load_remeshing(out / name / f"{name}.remeshing.npz")
        assert result.parts is not None and result.parts.n_parts == n_parts
        _, _, ir_face_component = connected_components(result.ir_faces, len(result.ir_vertices))
        sr_part = result.parts.sr_vertex(result.sr)
        landed = result.parts.ir_face[result.parametrization.sr_on_ir.face_index]
        assert np.array_equal(landed, sr_part)  # every SR vertex lies on a face of its own part
        assert connected_components(result.sr.faces, result.sr.n_vertices)[0] == n_parts
        # and every input vertex is explained by the SR surface of its own part
        assert np.array_equal(result.parts.sr_face(result.sr)[result.parametrization.ir_on_sr.face_index],
                              result.parts.ir_vertex)
        assert len(np.unique(ir_face_component)) == n_parts


def test_a_sequence_is_remeshed_once_and_transferred(remeshed_folder):
    from meshae.datasets.readers import read_mesh
    from meshae.remesh.pipeline import load_remeshing

    folder, out = remeshed_folder
    report = json.loads((out / "blob" / "report.json").read_text())
    assert report["kind"] == "sequence" and report["n_frames"] == 3 and report["template"]["frame"] == 0
    assert len(report["errors"]["ours"]["recerr_per_frame"]) == 3
    frames = np.load(out / "blob" / "blob.sr_frames.npz")
    result = load_remeshing(out / "blob" / "blob.remeshing.npz")
    assert frames["vertices"].shape == (3, result.sr.n_vertices, 3)
    assert np.allclose(frames["vertices"][0], result.sr.vertices, atol=1e-12)
    for t in range(3):
        ir = read_mesh(folder / f"blob_{t}.off")
        sr = read_mesh(out / "blob" / "frames" / f"blob_{t}.sr.obj")
        assert np.array_equal(sr.faces, result.sr.faces)
        assert np.allclose(sr.vertices, result.transfer(ir.vertices[None])[0], atol=1e-12)
        assert abs(np.ptp(sr.vertices[:, 0]) - np.ptp(ir.vertices[:, 0])) < 0.05  # follows the stretch


def test_console_script_is_installed():
    script = Path(sys.executable).parent / "meshae-remesh"
    if not script.exists():
        pytest.skip("meshae-remesh not installed in this environment (pip install -e .)")
    done = subprocess.run([str(script), "--help"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and "--config" in done.stdout


# --------------------------------------------------------------------------- post-check, refusals, config


def test_post_check_catches_a_collapsed_face():
    from meshae.remesh import pipeline
    from meshae.remesh.subdivide import subdivide

    sphere = trimesh.creation.icosphere(2)
    sr = subdivide(sphere.vertices, sphere.faces, 2)
    assert pipeline.check_surface(sr.vertices, sr.faces).ok
    collapsed = sr.vertices.copy()
    a, b, c = sr.faces[100]
    collapsed[b] = collapsed[c] = collapsed[a]  # one face shrunk to a point: zero area and a NaN normal
    check = pipeline.check_surface(collapsed, sr.faces)
    assert 100 in check.zero_area and 100 in check.nan_normals and not check.ok
    assert "zero-area" in check.describe()
    args = (collapsed, sr, sphere.vertices, sphere.faces, None, True)
    with pytest.raises(MeshDataError, match=r"zero-area faces.*degenerate: fail") as refused:
        pipeline._settle(*args, "fail", "collapsed.obj", "fitted")
    assert "collapsed.obj" in str(refused.value)
    repaired, report, messages = pipeline._settle(*args, "repair", "collapsed.obj", "fitted")
    assert pipeline.check_surface(repaired, sr.faces).ok and report["zero_area_faces"] >= 1
    assert report["repaired_vertices"] >= 3 and len(messages) == 1 and "repaired" in messages[0]
    # the repaired vertices are back on the surface
    from meshae.remesh.project import project_to_surface

    assert project_to_surface(repaired, sphere.vertices, sphere.faces).distance.max() < 1e-9
    with pytest.raises(ValueError, match="degenerate"):
        pipeline.RemeshConfig(degenerate="ignore")


def test_projection_within_parts_does_not_jump_to_a_closer_part():
    from meshae.remesh.project import project_to_surface

    upper = np.array([[0.0, 0, 1], [1, 0, 1], [0, 1, 1]])
    lower = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    vertices, faces = np.concatenate([upper, lower]), np.array([[0, 1, 2], [3, 4, 5]])
    point = np.array([[0.2, 0.2, 0.1]])  # closer to the lower triangle, but belongs to the upper part
    assert project_to_surface(point, vertices, faces).face_index[0] == 1
    own = project_to_surface(point, vertices, faces, point_parts=[0], face_parts=[0, 1])
    assert own.face_index[0] == 0 and np.allclose(own.points, [[0.2, 0.2, 1.0]])
    with pytest.raises(MeshDataError, match="no faces"):
        project_to_surface(point, vertices, faces, point_parts=[2], face_parts=[0, 1])


def test_a_refused_target_raises_mesh_data_error_naming_the_file(tmp_path):
    from meshae.cli import remesh
    from meshae.remesh.pipeline import remesh_mesh

    vertices, faces = torus()
    with pytest.raises(MeshDataError, match=r"ring\.ply: coarsening to 4 base faces refused") as refused:
        remesh_mesh(vertices, faces, {"coarsen": {"target_faces": 4}}, source="ring.ply", use_cache=False)
    assert refused.value.source == "ring.ply"
    folder = tmp_path / "in"
    folder.mkdir()
    _export(folder / "ring.ply", vertices, faces)
    with pytest.raises(SystemExit) as exited:
        remesh([str(folder / "ring.ply"), "-o", str(tmp_path / "out"), "--config", "tiny",
                "--set", "remesh.coarsen.target_faces=4", "--no-cache", "-q"])
    assert exited.value.code == 1
    item = json.loads((tmp_path / "out" / "summary.json").read_text())["items"][0]
    assert item["status"] == "failed" and "ring.ply" in item["error"] and "refused" in item["error"]


def test_topology_change_of_a_part_is_reported():
    from meshae.remesh.pipeline import PartLabels, _topology_report, CoarsenSettings

    vertices, faces = tube(0.3, 1.0)
    base_faces = trimesh.creation.icosahedron().faces  # pretend the tube coarsened to a closed sphere
    parts = PartLabels(ir_vertex=np.zeros(len(vertices), np.int64), ir_face=np.zeros(len(faces), np.int64),
                       base_face=np.zeros(len(base_faces), np.int64))
    report, warnings = _topology_report(faces, len(vertices), base_faces, parts, CoarsenSettings(target_faces=20))
    assert report["input"][0]["boundary_loops"] == 2 and report["base"][0]["euler"] == 2
    assert len(warnings) == 1 and "changed its topology" in warnings[0] and "k_nm = 10 k* = 200" in warnings[0]


def test_remesh_config_code_defaults_equal_default_yaml():
    from meshae.remesh.pipeline import RemeshConfig
    from meshae.run.remesh_folder import load_remesh_config

    assert RemeshConfig().to_dict() == load_remesh_config("default").to_dict()
    with pytest.raises(ValueError, match="no remesh config 'nope'"):
        load_remesh_config("nope")


# --------------------------------------------------------------------------- measurements (script)


def measure(config_name: str = "default", shapes=None) -> list[dict]:
    """RecErr (Table 7.1 protocol) of ``config_name`` on each test shape: the final SR mesh, the
    fit alone (before the unfitted guard) and the remeshing without fitting."""
    import time

    from meshae.geometry.normalize import normalize_to_unit_cube
    from meshae.remesh.pipeline import remesh_mesh, unfitted_remeshing
    from meshae.run.remesh_folder import load_remesh_config
    from meshae.studies.remeshing import remeshing_errors

    config = load_remesh_config(config_name)
    rows = []
    for name in shapes or SHAPES:
        vertices, faces = SHAPES[name]()
        began = time.perf_counter()
        result = remesh_mesh(vertices, faces, config, source=name, use_cache=False)
        seconds = time.perf_counter() - began
        plain = unfitted_remeshing(result, source=name)
        frames = normalize_to_unit_cube(vertices[None], keep_aspect=True, method="minmax")[0]
        ours = remeshing_errors(frames, faces, result.sr.faces, result.parametrization).errors[0]
        unfit = remeshing_errors(frames, faces, plain.sr.faces, plain.parametrization).errors[0]
        guard = result.diagnostics.get("guard") or {}
        # the guard's sums are in the fitting coordinates (centred, largest extent 2): to Table 7.1's min-max ones
        extent = np.ptp(vertices, axis=0).max()
        unit = (extent / np.ptp(vertices)) ** 2
        fit_alone = float(np.sum(guard["sum_sq_fitted"]) * unit) if guard else float(ours)
        rows.append({"shape": name, "parts": result.parts.n_parts if result.parts else 1, "base_faces": result.sr.n_base_faces,
                     "recerr": float(ours), "recerr_fit_alone": fit_alone, "recerr_unfitted": float(unfit),
                     "parts_kept_unfitted": len(guard.get("parts_unfitted", [])), "seconds": round(seconds, 1),
                     "warnings": list(result.warnings)})
    return rows


if __name__ == "__main__":
    import argparse
    import logging

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="default")
    parser.add_argument("--shapes", nargs="*", default=None, choices=sorted(SHAPES))
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING)
    print("| shape | parts | base faces | RecErr fit alone | RecErr no fit | RecErr final (guarded) | parts kept unfitted | s |")
    print("|---|---|---|---|---|---|---|---|")
    for row in measure(args.config, args.shapes):
        print(f"| {row['shape']} | {row['parts']} | {row['base_faces']} | {row['recerr_fit_alone']:.4g} | "
              f"{row['recerr_unfitted']:.4g} | {row['recerr']:.4g} | {row['parts_kept_unfitted']} | {row['seconds']} |",
              flush=True)
