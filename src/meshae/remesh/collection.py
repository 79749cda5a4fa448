"""SR collections: a prepared mesh collection remeshed to semi-regular connectivity (§6.2.4, §7.2).

For every sequence (one irregular connectivity) of a prepared collection, the remeshing of its
template (:func:`meshae.remesh.pipeline.remesh_mesh`, cached by content) is transferred to every
frame through the barycentric parametrization ``sr_on_ir``. The SR collection keeps, per
sequence, in the data contract of :mod:`meshae.datasets.contract`:

* ``<name>.npz`` / ``<name>.json`` — a :class:`MeshSequence` of the SR frames and SR faces, with
  the irregular sequence's split, frame labels and attributes;
* ``<name>.sr.npz`` — the SR hierarchy of the template (base mesh, level, patch table, vertex
  levels) and the parametrization both ways (SR→IR ``sr_on_ir`` and IR→SR ``ir_on_sr``
  barycentric maps), so that a reconstruction on the SR mesh can be carried back to the
  irregular mesh (:meth:`SemiRegularSequence.to_irregular`), where RecErr is measured (§8.2).

Both maps are affine-invariant (rows sum to one), so SR frames of *normalized* irregular frames
are the normalized SR frames: :meth:`SemiRegularSequence.from_irregular` is how models get their
SR inputs in the tables' [-1, 1] frame. SYN is already semi-regular (one patch):
:func:`native_semiregular` wraps it with identity maps.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from meshae.datasets.contract import MeshSequence, load_sequence, save_sequence
from meshae.errors import MeshDataError
from meshae.remesh.parametrize import BarycentricMap, Parametrization
from meshae.remesh.subdivide import SemiRegularMesh, grid_faces, grid_index
from meshae.utils.atomic import atomic_path, atomic_write_text

__all__ = [
    "SemiRegularSequence", "semiregular_sequence", "native_semiregular", "identity_map", "patch_table_of_grid",
    "patch_table_of_semiregular",
    "save_sr_collection", "load_sr_collection", "prepare_sr_collection",
]

SR_FORMAT_VERSION = 1
_HIERARCHY = ("base_vertices", "base_faces", "vertices", "faces", "face_base", "patch_vertices", "vertex_level")


@dataclass(eq=False)
class SemiRegularSequence:
    """One irregular sequence remeshed to SR connectivity.

    Attributes:
        sequence: the SR frames (``faces`` = SR faces), split/labels/attributes of the IR sequence.
        hierarchy: the template's SR mesh (patch table, base mesh, level).
        parametrization: ``sr_on_ir`` (SR vertices on IR faces) and ``ir_on_sr`` (IR vertices on SR faces).
        ir_faces: faces of the irregular connectivity (the target of ``sr_on_ir``).
    """

    sequence: MeshSequence
    hierarchy: SemiRegularMesh
    parametrization: Parametrization
    ir_faces: np.ndarray

    @property
    def name(self) -> str:
        return self.sequence.name

    @property
    def n_ir_vertices(self) -> int:
        return self.parametrization.sr_on_ir.n_target_vertices

    def from_irregular(self, ir_frames: np.ndarray) -> np.ndarray:
        """SR frames ``(T, n_sr, 3)`` of irregular frames ``(T, n_ir, 3)`` (any similarity frame)."""
        return self.parametrization.sr_on_ir.apply(ir_frames)

    def to_irregular(self, sr_values: np.ndarray) -> np.ndarray:
        """Carry SR vertex values ``(..., n_sr, d)`` (e.g. a reconstruction) back to the irregular mesh."""
        return self.parametrization.ir_on_sr.apply(sr_values)


def _check_same_connectivity(ir: MeshSequence, ir_faces: np.ndarray, n_ir: int, what: str) -> None:
    if n_ir != ir.n_vertices or np.asarray(ir_faces).shape != ir.faces.shape or not np.array_equal(ir_faces, ir.faces):
        raise MeshDataError(
            f"{what} was made for another connectivity ({n_ir} vertices, {len(ir_faces)} faces) than the "
            f"sequence ({ir.n_vertices} vertices, {len(ir.faces)} faces); re-run the remeshing", ir.name,
        )


def semiregular_sequence(ir: MeshSequence, remeshing) -> SemiRegularSequence:
    """The SR sequence of ``ir`` from the remeshing of its template (a :class:`RemeshResult`)."""
    param = remeshing.parametrization
    _check_same_connectivity(ir, remeshing.ir_faces, param.sr_on_ir.n_target_vertices, f"remeshing {remeshing.key[:12]}")
    frames = param.sr_on_ir.apply(np.asarray(ir.vertices, dtype=np.float64))
    sr_seq = replace(ir, faces=remeshing.sr.faces, vertices=frames.astype(np.float32),
                     source=f"{ir.source} (remeshed: {remeshing.key[:12]})",
                     info={**ir.info, "remeshing": {"key": remeshing.key, "config": remeshing.config,
                                                    "n_base_faces": remeshing.sr.n_base_faces, "level": remeshing.sr.level,
                                                    "n_ir_vertices": ir.n_vertices}})
    return SemiRegularSequence(sr_seq, remeshing.sr, param, np.asarray(ir.faces, dtype=np.int64))


def identity_map(faces: np.ndarray, n_vertices: int) -> BarycentricMap:
    """Every vertex of a mesh as a barycentric point of itself (one corner of a face holding it)."""
    faces = np.asarray(faces, dtype=np.int64)
    corner_of = np.full(n_vertices, -1, dtype=np.int64)
    flat = faces.reshape(-1)
    corner_of[flat[::-1]] = np.arange(flat.size)[::-1]  # first corner (face, slot) holding each vertex
    if (corner_of < 0).any():
        raise MeshDataError(f"{int((corner_of < 0).sum())} vertices lie in no face; no identity parametrization")
    barycentric = np.zeros((n_vertices, 3))
    barycentric[np.arange(n_vertices), corner_of % 3] = 1.0
    return BarycentricMap(corner_of // 3, barycentric, faces, n_vertices)


def patch_table_of_grid(barycentric: np.ndarray, level: int) -> np.ndarray:
    """``(1, P)`` patch table of a mesh that is one regular triangle grid of level ``level`` (SYN,
    §7.1.4), from its vertices' barycentric coordinates ``(n, 3)`` on the triangle's corners:
    the vertex at grid point ``(i, j)`` (barycentric ``(1 - (i+j)/N, i/N, j/N)``) in the order of
    :mod:`meshae.remesh.subdivide`."""
    side = 2**level
    i, j = (np.rint(np.asarray(barycentric)[:, k] * side).astype(np.int64) for k in (1, 2))
    table = np.full((side + 1) * (side + 2) // 2, -1, dtype=np.int64)
    table[grid_index(i, j, side)] = np.arange(len(i))
    if (table < 0).any() or len(i) != len(table):
        raise MeshDataError(f"{len(i)} barycentric points are not the {len(table)} points of a level-{level} grid")
    return table[None]


def patch_table_of_semiregular(faces: np.ndarray, base_faces: np.ndarray, level: int) -> np.ndarray:
    """``(nb, P)`` patch table of an SR mesh made elsewhere (the authors' GALLOP SR meshes,
    SOURCES.md 1c) from its connectivity alone: ``faces`` of the SR mesh and ``base_faces`` of its
    base mesh, whose vertices are the SR mesh's first vertices (as :mod:`meshae.remesh.subdivide`
    orders them).

    Row 0 of a patch (corner ``a`` to corner ``b``) is walked together with row 1, one up and one
    down triangle at a time, from the SR face at ``a`` that starts it; every further row is the
    apex of the up triangles on the row below. Every SR face at ``a`` is tried; the one whose rows
    end at the other two corners fixes the patch, oriented as the SR faces (``base_faces`` may be
    oriented either way). Written here because no mesh library recovers a subdivision hierarchy
    from a bare SR mesh; vectorized over (base face, start face) pairs.

    Raises:
        MeshDataError: a base face has no such patch, or the patches do not give the SR faces back.
    """
    faces, base_faces = np.asarray(faces, dtype=np.int64), np.asarray(base_faces, dtype=np.int64)
    side, n = 2**int(level), int(faces.max()) + 1
    if base_faces.max() >= n:
        raise MeshDataError(f"base faces index vertex {int(base_faces.max())}, the SR mesh has {n}")
    keys = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]) @ np.array([n, 1])
    apex = np.concatenate([faces[:, 2], faces[:, 0], faces[:, 1]])  # opposite the directed edge
    order = np.argsort(keys)
    keys, apex = keys[order], apex[order]

    def opposite(u, v):  # the third vertex of the SR face holding the directed edge u -> v, else -1
        key = u * n + v
        at = np.clip(np.searchsorted(keys, key), 0, len(keys) - 1)
        return np.where((u >= 0) & (v >= 0) & (keys[at] == key), apex[at], -1)

    # candidate starts: every SR face at every base face's first corner, rotated to begin there
    patch_of, start = [], []
    for slot in range(3):
        holds = faces[:, slot]
        pairs = np.nonzero(holds[None, :] == base_faces[:, 0][:, None])
        patch_of.append(pairs[0])
        start.append(np.roll(faces[pairs[1]], -slot, axis=1))
    patch_of, start = np.concatenate(patch_of), np.concatenate(start)
    rows = [[start[:, 0], start[:, 1]], [start[:, 2]]]  # rows[j][i] = grid point (i, j)
    for i in range(side - 1):
        rows[1].append(opposite(rows[1][i], rows[0][i + 1]))  # down triangle (i, 0)
        rows[0].append(opposite(rows[1][i + 1], rows[0][i + 1]))  # up triangle (i + 1, 0)
    for j in range(1, side):  # the apexes of the up triangles on row j
        rows.append([opposite(rows[j][i], rows[j][i + 1]) for i in range(side - j)])
    grid = np.stack([rows[j][i] for i in range(side + 1) for j in range(side + 1 - i)], axis=1)
    ends = grid[:, [grid_index(side, 0, side), grid_index(0, side, side)]]
    corners = base_faces[patch_of]
    fits = (grid >= 0).all(axis=1) & (np.sort(ends, axis=1) == np.sort(corners[:, 1:], axis=1)).all(axis=1)
    found = np.bincount(patch_of[fits], minlength=len(base_faces))
    if (found != 1).any():
        bad = np.nonzero(found != 1)[0]
        raise MeshDataError(f"{len(bad)} base faces (first: {base_faces[bad[0]].tolist()}) have {found[bad[0]]} "
                            f"level-{level} patches in the SR mesh, not one")
    table = np.empty((len(base_faces), grid.shape[1]), dtype=np.int64)
    table[patch_of[fits]] = grid[fits]
    rebuilt = np.sort(table[:, grid_faces(side)].reshape(-1, 3), axis=1)
    if len(rebuilt) != len(faces) or not np.array_equal(np.unique(rebuilt, axis=0), np.unique(np.sort(faces, axis=1), axis=0)):
        raise MeshDataError(f"the {len(base_faces)} recovered level-{level} patches do not give the {len(faces)} SR faces back")
    return table


def native_semiregular(sequence: MeshSequence, patch_vertices: np.ndarray, level: int) -> SemiRegularSequence:
    """A sequence that is semi-regular already (SYN, §7.1.4) with its patch table; identity maps.

    ``patch_vertices (nb, P)`` lists the vertex of every grid point ``(i, j)`` of each patch in
    the order of :mod:`meshae.remesh.subdivide`; the base mesh is the patches' corners.
    """
    patch_vertices = np.asarray(patch_vertices, dtype=np.int64)
    side = 2**level
    if patch_vertices.ndim != 2 or patch_vertices.shape[1] != (side + 1) * (side + 2) // 2:
        raise MeshDataError(f"patch table of shape {patch_vertices.shape} does not fit level {level}", sequence.name)
    corners = patch_vertices[:, [grid_index(0, 0, side), grid_index(side, 0, side), grid_index(0, side, side)]]
    template = np.asarray(sequence.vertices[0], dtype=np.float64)
    vertex_level = np.full(sequence.n_vertices, level, dtype=np.int64)
    vertex_level[np.unique(corners)] = 0
    # base faces index the SR vertices, as in subdivide() (whose base vertices come first);
    # base_vertices[base_faces] are the corner positions
    hierarchy = SemiRegularMesh(
        base_vertices=template, base_faces=corners, level=int(level), vertices=template,
        faces=patch_vertices[:, grid_faces(side)].reshape(-1, 3),
        face_base=np.repeat(np.arange(len(patch_vertices)), side * side), patch_vertices=patch_vertices,
        vertex_level=vertex_level,
    )
    same = identity_map(sequence.faces, sequence.n_vertices)
    param = Parametrization(sr_on_ir=same, ir_on_sr=same, sr_distance=np.zeros(sequence.n_vertices),
                            ir_distance=np.zeros(sequence.n_vertices))
    sr_seq = replace(sequence, info={**sequence.info, "remeshing": {"native": True, "level": int(level),
                                                                    "n_base_faces": len(patch_vertices)}})
    return SemiRegularSequence(sr_seq, hierarchy, param, np.asarray(sequence.faces, dtype=np.int64))


# --------------------------------------------------------------------------- on disk


def _sr_arrays(item: SemiRegularSequence) -> dict[str, np.ndarray]:
    arrays = {f"sr_{name}": np.asarray(getattr(item.hierarchy, name)) for name in _HIERARCHY}
    param = item.parametrization
    arrays.update(
        format_version=np.array(SR_FORMAT_VERSION), sr_level=np.array(item.hierarchy.level), ir_faces=item.ir_faces,
        sr_on_ir_face=param.sr_on_ir.face_index, sr_on_ir_barycentric=param.sr_on_ir.barycentric,
        ir_on_sr_face=param.ir_on_sr.face_index, ir_on_sr_barycentric=param.ir_on_sr.barycentric,
        sr_distance=param.sr_distance, ir_distance=param.ir_distance,
        n_ir_vertices=np.array(param.sr_on_ir.n_target_vertices),
    )
    return arrays


def _from_sr_arrays(sequence: MeshSequence, arrays: Mapping[str, np.ndarray], path: Path) -> SemiRegularSequence:
    if int(arrays["format_version"]) != SR_FORMAT_VERSION:
        raise MeshDataError(f"SR file format {int(arrays['format_version'])}, expected {SR_FORMAT_VERSION}", path)
    hierarchy = SemiRegularMesh(level=int(arrays["sr_level"]), **{n: np.asarray(arrays[f"sr_{n}"]) for n in _HIERARCHY})
    ir_faces = np.asarray(arrays["ir_faces"])
    n_ir, n_sr = int(arrays["n_ir_vertices"]), hierarchy.n_vertices
    if n_sr != sequence.n_vertices:
        raise MeshDataError(f"SR hierarchy has {n_sr} vertices, the SR frames {sequence.n_vertices}", path)
    param = Parametrization(
        sr_on_ir=BarycentricMap(np.asarray(arrays["sr_on_ir_face"]), np.asarray(arrays["sr_on_ir_barycentric"]), ir_faces, n_ir),
        ir_on_sr=BarycentricMap(np.asarray(arrays["ir_on_sr_face"]), np.asarray(arrays["ir_on_sr_barycentric"]),
                                np.asarray(sequence.faces, dtype=np.int64), n_sr),
        sr_distance=np.asarray(arrays["sr_distance"]), ir_distance=np.asarray(arrays["ir_distance"]),
    )
    return SemiRegularSequence(sequence, hierarchy, param, ir_faces)


def save_sr_collection(items: Sequence[SemiRegularSequence], directory: str | Path, info: Mapping | None = None) -> Path:
    """Write every SR sequence (frames + ``.sr.npz``) and ``index.json`` last, atomically."""
    directory = Path(directory)
    for item in items:
        save_sequence(item.sequence, directory)
        with atomic_path(directory / f"{item.name}.sr.npz") as tmp:
            with open(tmp, "wb") as handle:
                np.savez_compressed(handle, **_sr_arrays(item))
    index = {"format_version": SR_FORMAT_VERSION, "kind": "semiregular", "sequences": [i.name for i in items],
             "info": dict(info or {})}
    return atomic_write_text(directory / "index.json", json.dumps(index, indent=1, default=str))


def load_sr_collection(directory: str | Path) -> dict[str, SemiRegularSequence]:
    """``{sequence name: SemiRegularSequence}`` of a collection written by :func:`save_sr_collection`."""
    directory = Path(directory)
    index_path = directory / "index.json"
    if not index_path.exists():
        raise MeshDataError("not a prepared SR collection (index.json missing); run the prepare_sr stage", directory)
    index = json.loads(index_path.read_text())
    if index.get("kind") != "semiregular":
        raise MeshDataError("index.json is not that of an SR collection", index_path)
    items = {}
    for name in index["sequences"]:
        path = directory / f"{name}.sr.npz"
        if not path.exists():
            raise MeshDataError("SR hierarchy file is missing", path)
        with np.load(path, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
        items[name] = _from_sr_arrays(load_sequence(directory / f"{name}.npz"), arrays, path)
    return items


def prepare_sr_collection(
    sequences: Sequence[MeshSequence],
    out_dir: str | Path,
    remeshings: Mapping[str, str | Path] | None = None,
    native: Mapping[str, tuple[np.ndarray, int]] | None = None,
    info: Mapping | None = None,
) -> Path:
    """Build and save the SR collection of ``sequences``.

    Args:
        remeshings: ``{sequence name: remeshing npz}`` (:func:`meshae.remesh.pipeline.save_remeshing`
            of its template; Table 7.1's remesh jobs write them).
        native: ``{sequence name: (patch table, level)}`` for sequences that are SR already (SYN).

    Raises:
        MeshDataError: a sequence has neither, or its remeshing belongs to another connectivity.
    """
    from meshae.remesh.pipeline import load_remeshing

    remeshings, native = dict(remeshings or {}), dict(native or {})
    items = []
    for sequence in sequences:
        if sequence.name in native:
            items.append(native_semiregular(sequence, *native[sequence.name]))
        elif sequence.name in remeshings:
            items.append(semiregular_sequence(sequence, load_remeshing(remeshings[sequence.name])))
        else:
            raise MeshDataError("no remeshing given for this sequence (and it is not natively semi-regular)", sequence.name)
    return save_sr_collection(items, out_dir, info={**dict(info or {}),
                                                    "remeshings": {k: str(v) for k, v in remeshings.items()}})
