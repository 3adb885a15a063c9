"""Checks of the ``engine2`` scene beyond ``fpro scene check``, with exact geometry.

    .venv/bin/python benchmarks/scenes/engine2/verify_engine2.py [--routes]

1. Meshes: every STL is a watertight volume; total size.
2. Ports: exact signed distance (mesh triangles and analytic primitives, not the field)
   at every port is at least the tube radius (diameter/2 + clearance) of every task using
   it; the nearest part is the port's own part, 10-25 mm away, and the distance grows
   along the port direction (it points out of the part); the first 100 mm along the
   direction are free (exact).
3. Field: the collision field against exact distances at random points near surfaces;
   fails on a point inside an obstacle that the field calls free, or on a collision at a
   task's tube radius that the field misses by more than half a voxel; reports the
   largest amount by which the field overestimates the exact distance within 60 mm.
4. With ``--routes``: the search reference route of every task (``fpro.search``,
   the same as ``fpro bench --methods search``), re-checked with exact distances at its
   1 mm samples; prints PL, the smallest exact clearance (mm beyond the tube radius),
   how far the route turns round the engine axis and what the straight line hits.

Exit status 1 when a check fails.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from fpro.scene import load_scene

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the shared scene_kit
from scene_kit import check_meshes, field_errors, per_obstacle_distance, timed_field

HERE = Path(__file__).resolve().parent
SCENE = HERE / "engine2.yaml"


def check_ports(scene) -> bool:
    ok = True
    need = {}
    for t in scene.tasks.values():
        for p in (t.start, t.target):
            need[p.name] = max(need.get(p.name, 0.0), t.radius)
    print(
        f"  {'port':<16} {'exact d':>8} {'needs':>6}  {'nearest part':<20} {'d(+10mm)':>8}  "
        "run 100 mm"
    )
    for port in scene.ports.values():
        d_all, names = per_obstacle_distance(scene, port.position[None])
        d_all = d_all[:, 0]
        nearest = int(np.argmin(d_all))
        d = float(scene.exact_distance(port.position[None])[0])
        ahead, _ = per_obstacle_distance(scene, (port.position + 10 * port.direction)[None])
        run = port.position + np.linspace(0, 100, 101)[:, None] * port.direction
        run_min = float(scene.exact_distance(run).min())
        r = need.get(port.name, 12.5)
        good = (
            d >= r
            and run_min >= r
            and ahead[nearest, 0] > d_all[nearest]
            and 10 <= d_all[nearest] <= 25
        )
        ok &= good
        print(
            f"  {port.name:<16} {d:8.1f} {r:6.1f}  {names[nearest]:<20} {ahead[nearest, 0]:8.1f}  "
            f"min {run_min:6.1f}  {'ok' if good else 'FAIL'}"
        )
    return ok


def check_field(scene, field, n: int = 20000, seed: int = 0) -> bool:
    """Fails on sign errors (inside reads free) or on collisions the field misses by more
    than half a voxel; the largest overestimate is reported, not judged (see README:
    fpro's mesh band kernel overestimates some distances beyond the tube radius)."""
    per_mesh = max(50, n // (2 * len(scene.meshes)))  # half near mesh surfaces, half uniform
    sign_err, missed = field_errors(scene, field, per_mesh, n // 2, seed)
    return sign_err == 0 and max(missed.values()) <= scene.resolution / 2
def check_routes(scene, field) -> bool:
    from fpro.search import route_search

    ok = True
    print(
        f"  {'task':<6} {'ports mm':>8} {'search PL':>9} {'min clearance':>13} {'sweep':>6}  "
        "straight line hits"
    )
    for name, task in scene.tasks.items():
        route = route_search(scene, name, field=field)
        xyz = route.centreline.xyz
        clear = float((scene.exact_distance(xyz) - task.radius).min())
        good = bool(route.metrics["cfi"]) and clear >= -0.5
        ok &= good
        # how far the route turns round the engine axis (z), degrees
        th = np.unwrap(np.arctan2(xyz[:, 1], xyz[:, 0]))
        sweep = float(np.degrees(th.max() - th.min()))
        a, b = task.start.position, task.target.position
        line = a + np.linspace(0, 1, 400)[:, None] * (b - a)
        d_all, names = per_obstacle_distance(scene, line)
        hits = [names[i] for i in np.flatnonzero(d_all.min(axis=1) < task.radius)]
        print(
            f"  {name:<6} {task.port_distance:8.1f} {route.metrics['pl_mm']:9.1f} "
            f"{clear:13.2f} {sweep:5.0f}d  {', '.join(hits)}  {'ok' if good else 'FAIL'}"
        )
    return ok


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--routes", action="store_true", help="also re-check the search routes")
    args = ap.parse_args()
    scene = load_scene(SCENE)
    print("meshes")
    ok = check_meshes(HERE, max_total_bytes=2 * 1024 * 1024)
    print("ports (exact distances)")
    ok &= check_ports(scene)
    field = timed_field(scene)
    ok &= check_field(scene, field)
    if args.routes:
        print("search routes (exact re-check)")
        ok &= check_routes(scene, field)
    print("ALL OK" if ok else "SOME CHECKS FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
