"""BEAMS: a generated stand-in for the TRUCK car-crash data of §7.1.3 (which is not public).

TRUCK holds 32 frontal crash simulations x 30 time steps of six thin-walled components of a
pick-up truck (696 to 1,736 vertices each, every component its own mesh), whose front beams
deform in two patterns (Fig. 7.6). BEAMS reproduces that *structure* with a kinematic model of
crushed thin-walled beams. It is not a finite-element simulation; its purpose is to give the
methods of the thesis a collection with several connectivities, open boundaries, smooth
monotone deformation in time and two physically caused deformation clusters.

**Components** (:data:`COMPONENTS`, 6 by default). Each is a straight beam along its local
``x`` axis, ``X in [0, L]``, with a cross-section profile in ``(y, z)``: rectangular hollow
tubes (closed), an octagonal tube (closed), top-hat sections with flanges and a U-channel
(open profiles). A profile polyline is sampled with ``n_seg`` segments distributed over its
walls in proportion to their length (every corner is a vertex); ``n_along + 1`` rings of
profile points are joined by quads, each split along one diagonal chosen by a per-component
pattern (``"uniform"``, ``"alternating"`` checkerboard, ``"rows"``). Every component therefore
has its own connectivity and vertex count (714 to 1,952, all different; TRUCK: 696 to 1,736), and open boundaries:
both tube ends, plus the free flange edges of open profiles. Faces are oriented with normals
pointing away from the profile's inside. The component is placed at ``origin`` (a car-front
layout: two rails, two crash boxes, a channel, a sill).

**Simulations** (``n_simulations``, default 32). Per simulation ``s`` a ``numpy`` generator with
``seed`` draws, in this order:

* ``impact_speed`` ``v ~ U(0.8, 1.2)``; the crush displacement of the impacted end ``X = L`` is
  ``u(t) = u_max (2 tau - tau^2)``, ``tau = t / (T - 1)``, ``u_max = 0.22 v L`` — constant
  deceleration from the impact speed to rest: smooth, monotone, ``u(0) = 0``;
* ``eccentricity`` ``e`` in ``(0, 1)``, stratified (``(k + U(0,1)) / S`` for a random permutation
  ``k`` of ``0..S-1``): the load eccentricity relative to the critical one. **It decides the
  pattern**: ``e < 0.5`` -> pattern 0, ``e >= 0.5`` -> pattern 1 (stratification makes both
  patterns equally frequent for every seed);
* ``fold_wavelength`` factor ``k ~ U(1.2, 1.8)``: wall-fold wavelength ``lambda = k b``
  (``b``: the section width);
* ``hinge_position`` ``xi ~ U(0.35, 0.65)``: hinge at ``x_h = xi L``;
* ``imperfection`` amplitude ``a ~ U(0.6, 1.0)``: scales the wall folds (pattern 0) and the
  hinge kink (pattern 1).

All components of one simulation share its parameters and pattern (one crash). The fixed end
``X = 0`` never moves; frame ``t = 0`` is the undeformed rest shape.

**Pattern 0: axial crushing with progressive folding.** A fold zone grows from the impacted
end, ``d(t) = u(t) / eta`` long (``eta = 0.75``: the zone is compacted to a quarter of its
length). A material point ``X`` at depth ``s = X - (L - d)`` into the zone moves axially to
``X - eta max(s, 0)`` (so the end moves by exactly ``u``), and its wall folds along the profile
normal ``n`` by ``w = 0.22 a lambda sin(2 pi (L - X) / lambda) E(s) phi``: lobes alternate
inward/outward along the axis, neighbouring walls fold in opposite phase (``phi = +1 / -1`` by
wall, 0 at the stiff corners), and a lobe reaches full depth half a wavelength behind the fold
front (``E`` a smoothstep), so lobes form one after another from the impacted end.

**Pattern 1: global (Euler-type) bending at a hinge.** The beam stays straight up to a plastic
hinge of width ``1.5 b`` at ``x_h`` and rotates sideways (in ``x``-``y``, outward for the
component: ``side``) beyond it by ``theta(t) = theta_max u(t) / u_max``, where
``theta_max = arccos(1 - u_max / (L - x_h))`` is the angle whose rigid rotation shortens the beam
by ``u_max`` (so the end is crushed by ``u_max`` at the last step, and the rotation grows
smoothly from ``t = 0``, unlike the ``sqrt``-like onset of ``arccos(1 - u / (L - x_h))``).
The section turns with the centreline
``c(X) = int_0^X (cos phi, sin phi)``, ``phi = side * theta * G(X)`` (``G`` the smoothstep across
the hinge), and the walls kink at the hinge by ``0.2 a b (theta / (pi/2)) bump(X) phi`` along
the rotated normal. The impacted end moves sideways by about ``(L - x_h) sin theta``, while
in pattern 0 it does not move sideways at all: lateral end displacement against axial
shortening separates the two clusters.

**Split** (as TRUCK): the last 30% of the time steps of every simulation
(``t >= int(0.7 T)``, 9 of 30) and two entire simulations — one of each pattern, drawn by the
generator — are test.

**Layout.** One :class:`MeshSequence` per component, named after it; frames are
simulations x time steps (simulation-major); per-frame attributes ``simulation``, ``timestep``,
``pattern`` and ``crush`` (``u(t)`` of that component); per-simulation parameters in ``info``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.integrate import cumulative_trapezoid

from meshae.datasets.contract import MeshSequence
from meshae.datasets.folder import n_train_frames

CRUSH_FRACTION = 0.22
FOLD_COMPACTION = 0.75
LOBE_DEPTH = 0.22
HINGE_WIDTH = 1.5
HINGE_KINK = 0.2


@dataclass(frozen=True)
class BeamComponent:
    """One thin-walled beam: profile, size, mesh resolution and placement (module docstring)."""

    name: str
    profile: str  # "rect", "octagon", "hat", "u_channel"
    width: float  # extent in y
    height: float  # extent in z
    length: float
    n_along: int  # segments along the axis (n_along + 1 rings)
    n_seg: int  # segments around the profile
    diagonal: str  # "uniform", "alternating", "rows"
    origin: tuple[float, float, float]
    side: int  # bending direction in y for pattern 1

    @property
    def closed(self) -> bool:
        return self.profile in ("rect", "octagon")

    @property
    def n_vertices(self) -> int:
        return (self.n_along + 1) * (self.n_seg if self.closed else self.n_seg + 1)


COMPONENTS: tuple[BeamComponent, ...] = (
    BeamComponent("rail_left", "rect", 0.08, 0.12, 1.00, 36, 40, "uniform", (0.0, 0.45, 0.0), +1),
    BeamComponent("rail_right", "rect", 0.08, 0.12, 1.00, 42, 36, "alternating", (0.0, -0.45, 0.0), -1),
    BeamComponent("crash_box_left", "hat", 0.07, 0.06, 0.40, 20, 33, "rows", (1.0, 0.45, -0.03), +1),
    BeamComponent("crash_box_right", "hat", 0.07, 0.06, 0.40, 24, 29, "uniform", (1.0, -0.45, -0.03), -1),
    BeamComponent("channel", "u_channel", 0.07, 0.05, 0.80, 44, 24, "alternating", (0.2, 0.0, 0.10), +1),
    BeamComponent("sill", "octagon", 0.10, 0.10, 1.20, 60, 32, "rows", (-0.3, 0.70, -0.10), +1),
)


def profile_corners(component: BeamComponent) -> np.ndarray:
    """Corner points ``(k, 2)`` of the profile polyline in ``(y, z)`` (closed ones counter-clockwise)."""
    w, h = component.width / 2, component.height / 2
    if component.profile == "rect":
        return np.array([[w, -h], [w, h], [-w, h], [-w, -h]])
    if component.profile == "octagon":
        c = 0.3 * min(w, h)
        return np.array([[w, -h + c], [w, h - c], [w - c, h], [-w + c, h], [-w, h - c], [-w, -h + c],
                         [-w + c, -h], [w - c, -h]])
    if component.profile == "hat":
        flange = 0.3 * component.width
        return np.array([[w + flange, -h], [w, -h], [w, h], [-w, h], [-w, -h], [-w - flange, -h]])
    if component.profile == "u_channel":
        return np.array([[w, h], [w, -h], [-w, -h], [-w, h]])
    raise ValueError(f"unknown profile {component.profile!r}")


def sample_profile(component: BeamComponent) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Profile points ``(p, 2)``, unit normals ``(p, 2)`` and wall phases ``(p,)`` (module docstring)."""
    corners = profile_corners(component)
    ends = np.roll(corners, -1, axis=0) if component.closed else corners[1:]
    starts = corners if component.closed else corners[:-1]
    lengths = np.linalg.norm(ends - starts, axis=1)
    # Largest-remainder apportionment of n_seg segments to the walls, at least one each.
    quota = component.n_seg * lengths / lengths.sum()
    counts = np.maximum(np.floor(quota).astype(int), 1)
    counts[np.argsort(counts - quota)[: component.n_seg - counts.sum()]] += 1
    wall = np.repeat(np.arange(len(lengths)), counts)
    fraction = np.concatenate([np.arange(c) / c for c in counts])
    points = starts[wall] + fraction[:, None] * (ends - starts)[wall]
    tangent = (ends - starts)[wall] / lengths[wall, None]
    seg_normal = np.stack([tangent[:, 1], -tangent[:, 0]], axis=1)  # outward for counter-clockwise
    seg_phase = np.where(wall % 2 == 0, 1.0, -1.0)
    if component.closed:
        prev = np.roll(np.arange(len(points)), 1)
        normal = seg_normal + seg_normal[prev]
        phase = 0.5 * (seg_phase + seg_phase[prev])
    else:
        points = np.vstack([points, corners[-1]])
        seg_normal_ext = np.vstack([seg_normal[:1], seg_normal, seg_normal[-1:]])
        seg_phase_ext = np.concatenate([seg_phase[:1], seg_phase, seg_phase[-1:]])
        normal = seg_normal_ext[:-1] + seg_normal_ext[1:]
        phase = 0.5 * (seg_phase_ext[:-1] + seg_phase_ext[1:])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    return points, normal, phase


def beam_mesh(component: BeamComponent) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Rest mesh of a component in its local frame.

    Returns ``axial (n,)`` material coordinate X, ``section (n, 2)`` profile offsets,
    ``normal (n, 2)``, ``phase (n,)`` and ``faces (m, 3)``; vertex ``(ring i, point j)`` has index
    ``i * p + j``.
    """
    points, normal, phase = sample_profile(component)
    p = len(points)
    rings = np.linspace(0.0, component.length, component.n_along + 1)
    axial = np.repeat(rings, p)
    ii, jj = np.meshgrid(np.arange(component.n_along), np.arange(p if component.closed else p - 1), indexing="ij")
    ii, jj = ii.reshape(-1), jj.reshape(-1)
    a, b = ii * p + jj, ii * p + (jj + 1) % p
    c, d = b + p, a + p
    if component.diagonal == "uniform":
        flip = np.zeros_like(ii, dtype=bool)
    elif component.diagonal == "alternating":
        flip = (ii + jj) % 2 == 1
    elif component.diagonal == "rows":
        flip = ii % 2 == 1
    else:
        raise ValueError(f"unknown diagonal pattern {component.diagonal!r}")
    tri1 = np.where(flip[:, None], np.stack([a, b, d], 1), np.stack([a, b, c], 1))
    tri2 = np.where(flip[:, None], np.stack([b, c, d], 1), np.stack([a, c, d], 1))
    faces = np.stack([tri1, tri2], axis=1).reshape(-1, 3)
    return axial, np.tile(points, (len(rings), 1)), np.tile(normal, (len(rings), 1)), np.tile(phase, len(rings)), faces


def _smoothstep(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def simulation_parameters(n_simulations: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Draw the per-simulation parameters (module docstring) in a fixed order."""
    impact_speed = rng.uniform(0.8, 1.2, n_simulations)
    eccentricity = (rng.permutation(n_simulations) + rng.uniform(0.0, 1.0, n_simulations)) / n_simulations
    fold_wavelength = rng.uniform(1.2, 1.8, n_simulations)
    hinge_position = rng.uniform(0.35, 0.65, n_simulations)
    imperfection = rng.uniform(0.6, 1.0, n_simulations)
    return {
        "impact_speed": impact_speed, "eccentricity": eccentricity, "fold_wavelength": fold_wavelength,
        "hinge_position": hinge_position, "imperfection": imperfection,
        "pattern": (eccentricity >= 0.5).astype(np.int64),
    }


def crush_displacement(component: BeamComponent, impact_speed: float, n_timesteps: int) -> np.ndarray:
    """``u(t)`` of the impacted end, ``(T,)``: constant deceleration, ``u(0) = 0``."""
    tau = np.linspace(0.0, 1.0, n_timesteps)
    return CRUSH_FRACTION * impact_speed * component.length * (2.0 * tau - tau**2)


def deform_component(
    component: BeamComponent, sim: dict[str, float], n_timesteps: int, n_fine: int = 1024
) -> np.ndarray:
    """Frames ``(T, n, 3)`` of one component in one simulation (local frame, module docstring)."""
    axial, section, normal, phase, _ = beam_mesh(component)
    length, b = component.length, max(component.width, component.height)
    u = crush_displacement(component, sim["impact_speed"], n_timesteps)[:, None]  # (T, 1)
    y, z = section[:, 0], section[:, 1]
    frames = np.empty((n_timesteps, len(axial), 3))
    if sim["pattern"] == 0:
        wavelength = sim["fold_wavelength"] * b
        zone = np.minimum(u / FOLD_COMPACTION, length)
        depth = np.maximum(axial[None, :] - (length - zone), 0.0)  # (T, n)
        lobes = np.sin(2.0 * np.pi * (length - axial) / wavelength)[None, :] * _smoothstep(depth / (wavelength / 2))
        fold = LOBE_DEPTH * sim["imperfection"] * wavelength * lobes * phase[None, :]
        frames[..., 0] = axial[None, :] - FOLD_COMPACTION * depth
        frames[..., 1] = y[None, :] + fold * normal[None, :, 0]
        frames[..., 2] = z[None, :] + fold * normal[None, :, 1]
        return frames
    x_hinge = sim["hinge_position"] * length
    width = HINGE_WIDTH * b
    u_max = crush_displacement(component, sim["impact_speed"], 2)[-1]
    theta_max = np.arccos(np.clip(1.0 - u_max / (length - x_hinge), -1.0, 1.0))
    theta = theta_max * u[:, 0] / u_max  # (T,): grows with u, smoothly from t = 0
    fine = np.linspace(0.0, length, n_fine)
    turn = _smoothstep((fine - (x_hinge - width / 2)) / width)
    angle_fine = component.side * theta[:, None] * turn[None, :]  # (T, n_fine)
    # Centreline c(X) = int_0^X (cos phi, sin phi); x as X + int (cos phi - 1) so t = 0 is exact.
    cx_fine = cumulative_trapezoid(np.cos(angle_fine) - 1.0, fine, axis=1, initial=0.0)
    cy_fine = cumulative_trapezoid(np.sin(angle_fine), fine, axis=1, initial=0.0)
    # linear interpolation of the uniform fine grid at the vertices' X, all frames at once
    position = axial / length * (n_fine - 1)
    left = np.minimum(np.floor(position).astype(np.int64), n_fine - 2)
    weight = (position - left)[None, :]
    cx = axial[None, :] + (1 - weight) * cx_fine[:, left] + weight * cx_fine[:, left + 1]
    cy = (1 - weight) * cy_fine[:, left] + weight * cy_fine[:, left + 1]
    g = _smoothstep((axial - (x_hinge - width / 2)) / width)
    angle = component.side * theta[:, None] * g[None, :]  # (T, n)
    bump = 4.0 * g * (1.0 - g)
    kink = HINGE_KINK * sim["imperfection"] * b * (theta[:, None] / (np.pi / 2)) * (bump * phase)[None, :]
    ny, nz = normal[:, 0][None, :], normal[:, 1][None, :]
    y_local = y[None, :] + kink * ny
    z_local = z[None, :] + kink * nz
    cos_a, sin_a = np.cos(angle), np.sin(angle)
    frames[..., 0] = cx - y_local * sin_a
    frames[..., 1] = cy + y_local * cos_a
    frames[..., 2] = z_local
    return frames


def make_beams(
    n_simulations: int = 32,
    n_timesteps: int = 30,
    seed: int = 0,
    test_fraction_time: float = 0.3,
    n_test_simulations: int = 2,
    components: list[str] | None = None,
) -> list[MeshSequence]:
    """The BEAMS dataset: one :class:`MeshSequence` per component (module docstring).

    Args:
        n_simulations: number of crash simulations (>= 2; both patterns appear from 2 on).
        n_timesteps: time steps per simulation, ``t = 0`` undeformed.
        seed: seed of the parameter generator; same seed, same dataset.
        test_fraction_time: the last fraction of time steps of every simulation is test.
        n_test_simulations: entire simulations in the test set (alternating patterns).
        components: names of the components to generate (default all of :data:`COMPONENTS`).
    """
    if n_simulations < 2:
        raise ValueError(f"BEAMS needs at least 2 simulations, got {n_simulations}")
    if n_timesteps < 2:
        raise ValueError(f"BEAMS needs at least 2 time steps, got {n_timesteps}")
    chosen = list(COMPONENTS)
    if components is not None:
        known = {c.name: c for c in COMPONENTS}
        unknown = [name for name in components if name not in known]
        if unknown:
            raise ValueError(f"unknown BEAMS components {unknown}; available: {sorted(known)}")
        chosen = [known[name] for name in components]
    rng = np.random.default_rng(seed)
    params = simulation_parameters(n_simulations, rng)
    by_pattern = [rng.permutation(np.flatnonzero(params["pattern"] == k)) for k in (0, 1)]
    test_sims = [int(by_pattern[k % 2][k // 2]) for k in range(min(n_test_simulations, n_simulations - 1))
                 if k // 2 < len(by_pattern[k % 2])]
    n_train_steps = n_train_frames(n_timesteps, 1.0 - test_fraction_time)
    simulation = np.repeat(np.arange(n_simulations), n_timesteps)
    timestep = np.tile(np.arange(n_timesteps), n_simulations)
    is_test = (timestep >= n_train_steps) | np.isin(simulation, test_sims)
    split = np.where(is_test, "test", "train").tolist()
    sims = [{key: values[s].item() for key, values in params.items()} for s in range(n_simulations)]
    sequences = []
    for component in chosen:
        _, _, _, _, faces = beam_mesh(component)
        frames = np.concatenate([deform_component(component, sim, n_timesteps) for sim in sims])
        frames += np.asarray(component.origin)
        crush = np.concatenate([crush_displacement(component, sim["impact_speed"], n_timesteps) for sim in sims])
        sequences.append(
            MeshSequence(
                name=component.name, faces=faces, vertices=frames, split=split,
                frame_labels=[f"sim{s:02d}-t{t:02d}" for s, t in zip(simulation, timestep)],
                attributes={
                    "simulation": simulation.tolist(), "timestep": timestep.tolist(),
                    "pattern": params["pattern"][simulation].tolist(), "crush": crush.tolist(),
                },
                source=f"meshae.datasets.beams.make_beams(seed={seed})",
                units="m",
                info={
                    "generator": "meshae.datasets.beams", "stand_in_for": "TRUCK (§7.1.3), not public",
                    "seed": seed, "n_simulations": n_simulations, "n_timesteps": n_timesteps,
                    "test_simulations": test_sims, "n_train_timesteps": n_train_steps,
                    "component": asdict(component),
                    "simulations": {key: values.tolist() for key, values in params.items()},
                    "patterns": {"0": "axial crushing, progressive folding", "1": "global bending at a hinge"},
                },
            )
        )
    return sequences
