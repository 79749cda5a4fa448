"""Why the camel's Table 7.1 error does not follow its template fit: a control on the horse.

    .venv/bin/python benchmarks/bench_derived_frames.py      # ~2 min (the remeshings are cached by content)

The camel's irregular frames are derived from the authors' SR frames (SOURCES.md 1d): every
vertex of the reference mesh is projected onto the authors' SR template and follows its face
affinely. This derives horse frames the same way and measures the horse's remeshing with and
without the level-4 polish (``conf/remesh/gallop_horse.yaml``) on the original and on the derived
frames (Table 7.1's RecErr and Hausdorff × |V|, frames 0, 4, ..., 44). Measured 2026-12-18:
the polish improves the original frames (0.0348 -> 0.0325) and worsens the derived ones
(0.0525 -> 0.0563), as it worsens the camel's.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import numpy as np


def derived_frames(root: Path, animal: str, reference: np.ndarray) -> np.ndarray:
    """Frames of ``animal`` rebuilt from the authors' SR frames as SOURCES.md 1d rebuilds the camel's,
    in Table 7.1's [-1, 1] coordinates (min-max over all frames)."""
    from meshae.datasets.gallop import load_gallop_semiregular
    from meshae.datasets.readers import read_mesh
    from meshae.geometry.normalize import normalize_to_unit_cube
    from meshae.remesh.project import project_to_surface

    theirs = load_gallop_semiregular(root, [animal])[0]
    template = read_mesh(theirs.info["template_projected"])
    projection = project_to_surface(reference, template.vertices, template.faces)
    corners = template.faces[projection.face_index]
    frames = np.einsum("vk,tvkd->tvd", projection.barycentric, np.asarray(theirs.vertices)[:, corners])
    return normalize_to_unit_cube(frames, keep_aspect=True, method="minmax")[0]


def main() -> None:
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args()  # no options; --help
    from meshae.datasets.gallop import load_gallop, load_gallop_reference_pose
    from meshae.paths import shared_data_dir
    from meshae.remesh.pipeline import remesh_mesh
    from meshae.run.remesh_folder import load_remesh_config
    from meshae.studies.remeshing import normalized_frames, remeshing_errors

    root = shared_data_dir() / "gallop"
    sequence = load_gallop(root, ["horse"])[0]
    reference = load_gallop_reference_pose(root, "horse", sequence.faces)
    frames = {"original": normalized_frames(sequence), "derived": derived_frames(root, "horse", reference)}
    config = load_remesh_config("gallop_horse")
    configs = {"with the polish": config, "without it": replace(config, stages=config.stages[:2], stage_levels=None)}
    for name, setting in configs.items():
        result = remesh_mesh(reference, sequence.faces, setting, source="gallop/horse")
        for kind, values in frames.items():
            errors = remeshing_errors(values, sequence.faces, result.sr.faces, result.parametrization, frames=range(0, 48, 4))
            print(f"horse {name:<16} {kind:>8} frames: RecErr {errors.errors.mean():.4f}, "
                  f"Hausdorff x |V| {errors.hausdorff.mean() * errors.n_ir_vertices:.1f}", flush=True)


if __name__ == "__main__":
    main()
