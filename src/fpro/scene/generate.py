"""Seeded random scenes for robustness tests of routing: every task has a pipe.

Each task's ports are the ends of a random manufacturable witness pipe (κ/τ nodes inside
Eq. 19 for the scene's R_min, straight at both ends, inside the bounds), and an obstacle
is kept only when it stays clear of every witness by the pipe radius plus
``WITNESS_GAP_MM``. So every task admits at least one collision-free pipe of the paper's
model, and a router that fails one has failed, not met an impossible task.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from fpro.errors import FproError
from fpro.geometry.path import PipePath, StartPose
from fpro.manufacturing.feasible import tau_cap
from fpro.manufacturing.params import BendLimits
from fpro.scene.loader import Scene, build_scene
from fpro.scene.model import SceneSpec
from fpro.scene.primitives import pack_primitives, primitive_distance

KINDS = ("box", "sphere", "cylinder", "cone", "torus", "capsule")
#: Clearance every obstacle keeps from the witness pipes beyond the pipe radius, mm.
WITNESS_GAP_MM = 3.0
#: Witness pipes: straight end runs, node spacing and node count ranges, mm.
END_RUN_MM = (30.0, 60.0)
NODE_SPACING_MM = (30.0, 70.0)
INNER_NODES = (3, 9)
_TRIES = 2000


def _obstacle(kind: str, rng: np.random.Generator, lo: np.ndarray, hi: np.ndarray, size: float):
    centre = rng.uniform(lo + size, hi - size).round(1).tolist()
    axis = rng.normal(size=3)
    axis = (axis / np.linalg.norm(axis)).round(4).tolist()
    r = float(rng.uniform(0.2, 0.5) * size)
    length = float(rng.uniform(0.8, 2.0) * size)
    if kind == "box":
        return {
            "type": kind,
            "position": centre,
            "rotation_deg": rng.uniform(-90, 90, 3).round(1).tolist(),
            "size": rng.uniform(0.4, 1.2, 3).round(3).__mul__(size).tolist(),
        }
    if kind == "sphere":
        return {"type": kind, "position": centre, "radius": r}
    if kind == "cylinder" or kind == "capsule":
        return {"type": kind, "position": centre, "axis": axis, "radius": r, "length": length}
    if kind == "cone":
        return {
            "type": kind,
            "position": centre,
            "axis": axis,
            "radius_start": r,
            "radius_end": float(rng.uniform(0.0, 1.0) * r),
            "length": length,
        }
    return {
        "type": kind,
        "position": centre,
        "axis": axis,
        "major_radius": size * 0.6,
        "minor_radius": r * 0.3,
    }


def _witness(rng: np.random.Generator, lo: np.ndarray, hi: np.ndarray, diameter: float,
             limits: BendLimits) -> PipePath | None:  # fmt: skip
    """A random manufacturable pipe inside the bounds (module docstring), or None."""
    r_min = limits.R_min_mm
    n_inner = int(rng.integers(INNER_NODES[0], INNER_NODES[1] + 1))
    runs = rng.uniform(*END_RUN_MM, 2)
    gaps = np.concatenate([[runs[0]], rng.uniform(*NODE_SPACING_MM, n_inner + 1), [runs[1]]])
    s = np.concatenate([[0.0], np.cumsum(gaps)])
    kappa = np.zeros(s.size)
    kappa[2:-2] = rng.uniform(0.3, 1.0, n_inner) / r_min
    cap = tau_cap(kappa, r_min)
    tau = rng.uniform(-1.0, 1.0, s.size) * cap
    direction = rng.normal(size=3)
    margin = diameter / 2 + WITNESS_GAP_MM
    start = rng.uniform(lo + margin, hi - margin)
    path = PipePath(s, kappa, tau, StartPose.from_direction(start, direction), diameter,
                    theta=float(rng.uniform(0.0, 2.0 * np.pi)))  # fmt: skip
    xyz = path.sample(5.0).xyz
    if np.any(xyz < lo + margin) or np.any(xyz > hi - margin):
        return None
    return path


def random_scene(seed: int, **options: Any) -> Scene:
    """A random scene (:func:`random_scene_with_witnesses` without the witnesses)."""
    return random_scene_with_witnesses(seed, **options)[0]


def random_scene_with_witnesses(
    seed: int,
    *,
    n_obstacles: int = 10,
    n_tasks: int = 2,
    size_mm: tuple[float, float, float] = (600.0, 400.0, 400.0),
    obstacle_mm: float = 60.0,
    resolution: float = 10.0,
    diameter: float = 25.0,
) -> tuple[Scene, list[PipePath]]:
    """A random scene and its witnesses: ``n_tasks`` witness pipes (module docstring) in a box of
    ``size_mm``, their ends the ports, and ``n_obstacles`` primitives of every kind that
    clear them. The same seed gives the same scene."""
    rng = np.random.default_rng(seed)
    lo, hi = np.zeros(3), np.asarray(size_mm, dtype=float)
    limits = BendLimits()
    witnesses: list[PipePath] = []
    for _ in range(_TRIES):
        if len(witnesses) == n_tasks:
            break
        path = _witness(rng, lo, hi, diameter, limits)
        if path is not None:
            witnesses.append(path)
    if len(witnesses) < n_tasks:
        raise FproError(f"random_scene({seed}): no room for {n_tasks} pipes; enlarge size_mm")
    samples = np.concatenate([w.sample(2.0).xyz for w in witnesses])
    base = {"name": f"random-{seed}", "bounds": {"min": lo.tolist(), "max": hi.tolist()},
            "resolution": resolution}  # fmt: skip
    obstacles: list[dict] = []
    for _ in range(_TRIES):
        if len(obstacles) == n_obstacles:
            break
        candidate = _obstacle(KINDS[len(obstacles) % len(KINDS)], rng, lo, hi, obstacle_mm)
        spec = SceneSpec.model_validate({**base, "obstacles": [candidate]})
        gap = primitive_distance(pack_primitives(spec.obstacles), samples).min()
        if gap >= diameter / 2 + WITNESS_GAP_MM:
            obstacles.append(candidate)
    ports, pipes = [], []
    for i, w in enumerate(witnesses):
        end = w.sample(1.0)
        for name, position, direction in ((f"port-{2 * i}", end.xyz[0], end.tangent[0]),
                                          (f"port-{2 * i + 1}", end.xyz[-1], -end.tangent[-1])):
            ports.append({"name": name, "position": position.round(3).tolist(),
                          "direction": direction.round(9).tolist(), "diameter": diameter})
        pipes.append({"name": f"R-{i + 1}", "start": f"port-{2 * i}",
                      "target": f"port-{2 * i + 1}", "diameter": diameter})  # fmt: skip
    spec = SceneSpec.model_validate({**base, "obstacles": obstacles, "ports": ports,
                                     "pipes": pipes})  # fmt: skip
    return build_scene(spec, file=f"random_scene({seed})"), witnesses
