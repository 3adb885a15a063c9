"""Seeded random scenes for robustness tests of the routing environment."""

from __future__ import annotations

import numpy as np

from fpro.errors import FproError
from fpro.scene.loader import Scene, build_scene
from fpro.scene.model import SceneSpec

KINDS = ("box", "sphere", "cylinder", "cone", "torus", "capsule")
PORT_RUN_MM = 60.0  # each port's direction is free of obstacles this far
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


def random_scene(
    seed: int,
    *,
    n_obstacles: int = 10,
    n_tasks: int = 2,
    size_mm: tuple[float, float, float] = (600.0, 400.0, 400.0),
    obstacle_mm: float = 60.0,
    resolution: float = 10.0,
    diameter: float = 25.0,
) -> Scene:
    """A random scene: ``n_obstacles`` primitives of every kind in a box of ``size_mm`` and
    ``n_tasks`` tasks whose ports lie in free space (at the pipe radius) with free runs
    along their directions. The same seed gives the same scene."""
    rng = np.random.default_rng(seed)
    lo, hi = np.zeros(3), np.asarray(size_mm, dtype=float)
    obstacles = [
        _obstacle(KINDS[i % len(KINDS)], rng, lo, hi, obstacle_mm) for i in range(n_obstacles)
    ]
    base = {
        "name": f"random-{seed}",
        "bounds": {"min": lo.tolist(), "max": hi.tolist()},
        "resolution": resolution,
        "obstacles": obstacles,
    }
    probe = build_scene(SceneSpec.model_validate(base), file=f"random_scene({seed})")
    radius = diameter / 2
    ports = []
    for _ in range(_TRIES):
        if len(ports) == 2 * n_tasks:
            break
        p = rng.uniform(lo + radius, hi - radius)
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        run = p + np.linspace(0.0, PORT_RUN_MM, 13)[:, None] * d
        if (probe.exact_distance(run) >= radius + 1.0).all():
            ports.append(
                {
                    "name": f"port-{len(ports)}",
                    "position": p.round(2).tolist(),
                    "direction": d.round(6).tolist(),
                    "diameter": diameter,
                }
            )
    if len(ports) < 2 * n_tasks:
        raise FproError(f"random_scene({seed}): no room for {n_tasks} tasks; use fewer obstacles")
    pipes = [
        {
            "name": f"R-{i + 1}",
            "start": ports[2 * i]["name"],
            "target": ports[2 * i + 1]["name"],
            "diameter": diameter,
        }
        for i in range(n_tasks)
    ]
    spec = SceneSpec.model_validate({**base, "ports": ports, "pipes": pipes})
    return build_scene(spec, file=f"random_scene({seed})")
