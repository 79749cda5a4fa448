"""Human body datasets: FAUST and SCAPE registrations (§7.1.2).

**FAUST** [BRLB14]: 100 registrations ``tr_reg_000.ply`` ... ``tr_reg_099.ply`` (binary PLY,
6,890 vertices, 13,776 faces, one connectivity), looked for in ``root``,
``root/training/registrations`` and ``root/MPI-FAUST/training/registrations``. Registration
``i`` shows individual ``i // 10`` in pose ``i % 10``; these are the attributes ``subject`` and
``pose``. The two protocols of §7.1.2, 20% test each:

* ``"unknown_individuals"``: all poses of two individuals are test (``test_subjects``,
  default ``(8, 9)``: the thesis does not say which two);
* ``"unknown_poses"``: two poses of every individual are test (``test_poses``, default
  ``(8, 9)``, likewise our choice).

The thesis also rotates the meshes about the vertical axis so that all individuals face the
same direction. With ``align_facing=True`` (default for FAUST) every registration is rotated
about the vertical axis (``vertical_axis``, FAUST: ``y``) through its centroid by the angle that
best aligns it, in the least-squares sense, with the first registration: the registrations are
in 1-to-1 correspondence, so the angle has the closed form of a 2-D Procrustes problem
(:func:`align_about_vertical`). The angles are kept in the attribute ``facing_rotation_deg``.
FAUST's license forbids redistribution: the files must be obtained from the MPI and put under
``data/raw/faust/``.

**SCAPE** [ASK+05]: 71 meshes ``mesh000.ply`` ... ``mesh070.ply`` of one individual (12,499
vertices, one connectivity), in ``root`` or ``root/meshes``. For the "unknown poses"
experiment the thesis adds ten SCAPE shapes to the test set: ``n_test = 10`` meshes drawn with
``numpy.random.default_rng(seed)`` (which ten is not stated in the thesis). ``align_facing``
defaults to ``False`` for SCAPE (one individual from one scanner; its up axis is not verified
here).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Sequence

import numpy as np

from meshae.datasets.contract import MeshSequence
from meshae.datasets.folder import random_split
from meshae.datasets.readers import read_sequence

FAUST_PROTOCOLS = ("unknown_individuals", "unknown_poses")
FAUST_POSES_PER_SUBJECT = 10
_FAUST_FILE = re.compile(r"^tr_reg_(\d{3})\.ply$")
_SCAPE_FILE = re.compile(r"^mesh(\d{3})\.ply$")


def _numbered_files(folders: Sequence[Path], pattern: re.Pattern) -> tuple[Path | None, list[tuple[int, Path]]]:
    for folder in folders:
        if folder.is_dir():
            found = sorted(
                (int(m.group(1)), p) for p in folder.iterdir() if (m := pattern.match(p.name)) and p.is_file()
            )
            if found:
                return folder, found
    return None, []


def align_about_vertical(
    frames: np.ndarray, reference: int = 0, vertical_axis: int = 1
) -> tuple[np.ndarray, np.ndarray]:
    """Rotate frames ``(T, n, 3)`` about the vertical axis through their centroids to face like
    frame ``reference``; return the rotated frames and the angles (radians, ``(T,)``).

    For centred frames ``a`` and reference ``b`` with in-plane coordinates ``(p, q)`` (the two
    axes other than ``vertical_axis``, cyclic order), the rotation ``p' = p cos t - q sin t``,
    ``q' = p sin t + q cos t`` maximising ``sum <b, R a>`` has
    ``t = atan2(sum b_q a_p - b_p a_q, sum b_p a_p + b_q a_q)`` (2-D Procrustes).
    """
    frames = np.asarray(frames, dtype=np.float64)
    i, j = (vertical_axis + 1) % 3, (vertical_axis + 2) % 3
    centre = frames.mean(axis=1, keepdims=True)
    a = frames - centre
    b = a[reference]
    sin_part = (b[None, :, j] * a[..., i] - b[None, :, i] * a[..., j]).sum(1)
    cos_part = (b[None, :, i] * a[..., i] + b[None, :, j] * a[..., j]).sum(1)
    angle = np.arctan2(sin_part, cos_part)
    c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
    rotated = a.copy()
    rotated[..., i] = a[..., i] * c - a[..., j] * s
    rotated[..., j] = a[..., i] * s + a[..., j] * c
    return rotated + centre, angle


def faust_folders(root: str | Path) -> list[Path]:
    """The folders searched for ``tr_reg_XXX.ply``, in order."""
    root = Path(root)
    return [root, root / "training" / "registrations", root / "MPI-FAUST" / "training" / "registrations"]


def load_faust(
    root: str | Path,
    protocol: str = "unknown_individuals",
    test_subjects: Sequence[int] = (8, 9),
    test_poses: Sequence[int] = (8, 9),
    align_facing: bool = True,
    vertical_axis: int = 1,
) -> list[MeshSequence]:
    """FAUST registrations as one :class:`MeshSequence` ``"faust"`` with a §7.1.2 split.

    Raises:
        FileNotFoundError: no ``tr_reg_XXX.ply`` in any searched folder.
        MeshDataError: a registration is unreadable or has another connectivity (named).
        ValueError: unknown protocol.
    """
    if protocol not in FAUST_PROTOCOLS:
        raise ValueError(f"unknown FAUST protocol {protocol!r}; choose one of {FAUST_PROTOCOLS}")
    folder, found = _numbered_files(faust_folders(root), _FAUST_FILE)
    if folder is None:
        raise FileNotFoundError(
            f"no FAUST registrations tr_reg_XXX.ply in {', '.join(map(str, faust_folders(root)))}; FAUST may not "
            "be redistributed: download it from https://faust-leaderboard.is.tuebingen.mpg.de/ and put "
            "training/registrations/tr_reg_*.ply under data/raw/faust/"
        )
    ids = np.array([i for i, _ in found])
    faces, frames = read_sequence([p for _, p in found])
    angles = np.zeros(len(frames))
    if align_facing:
        frames, angles = align_about_vertical(frames, 0, vertical_axis)
    subject, pose = ids // FAUST_POSES_PER_SUBJECT, ids % FAUST_POSES_PER_SUBJECT
    is_test = np.isin(subject, test_subjects) if protocol == "unknown_individuals" else np.isin(pose, test_poses)
    return [
        MeshSequence(
            name="faust", faces=faces, vertices=frames, split=np.where(is_test, "test", "train").tolist(),
            frame_labels=[p.stem for _, p in found],
            attributes={
                "subject": subject.tolist(), "pose": pose.tolist(), "registration": ids.tolist(),
                "facing_rotation_deg": np.degrees(angles).tolist(),
            },
            source=str(folder), units="m",
            info={
                "dataset": "faust", "protocol": protocol, "test_subjects": list(map(int, test_subjects)),
                "test_poses": list(map(int, test_poses)), "rotated_to_common_facing": align_facing,
                "vertical_axis": vertical_axis,
            },
        )
    ]


def scape_folders(root: str | Path) -> list[Path]:
    root = Path(root)
    return [root, root / "meshes"]


def load_scape(
    root: str | Path, n_test: int = 10, seed: int = 0, align_facing: bool = False, vertical_axis: int = 1
) -> list[MeshSequence]:
    """SCAPE meshes ``meshXXX.ply`` as one :class:`MeshSequence` ``"scape"``.

    ``n_test`` meshes (default 10, §7.1.2) are drawn as test with ``default_rng(seed)``.

    Raises:
        FileNotFoundError: no ``meshXXX.ply`` in ``root`` or ``root/meshes``.
    """
    folder, found = _numbered_files(scape_folders(root), _SCAPE_FILE)
    if folder is None:
        raise FileNotFoundError(
            f"no SCAPE meshes meshXXX.ply in {', '.join(map(str, scape_folders(root)))}; put the 71 SCAPE "
            "meshes (mesh000.ply ... mesh070.ply) under data/raw/scape/ or set MESHAE_SHARED_DATA"
        )
    if not 0 <= n_test <= len(found):
        raise ValueError(f"n_test must lie in [0, {len(found)}], got {n_test}")
    faces, frames = read_sequence([p for _, p in found])
    angles = np.zeros(len(frames))
    if align_facing:
        frames, angles = align_about_vertical(frames, 0, vertical_axis)
    split = random_split(len(found), n_test / len(found), seed)
    ids = [i for i, _ in found]
    return [
        MeshSequence(
            name="scape", faces=faces, vertices=frames, split=split, frame_labels=[p.stem for _, p in found],
            attributes={"mesh_id": ids, "facing_rotation_deg": np.degrees(angles).tolist()},
            source=str(folder), units="unknown",
            info={"dataset": "scape", "n_test": n_test, "seed": seed, "rotated_to_common_facing": align_facing,
                  "vertical_axis": vertical_axis},
        )
    ]
