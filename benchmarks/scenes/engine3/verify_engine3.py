"""Checks of the ``engine3`` scene beyond ``fpro scene check``, with exact geometry.

    .venv/bin/python benchmarks/scenes/engine3/verify_engine3.py [--routes]

1. Meshes: every STL is a watertight volume; total size.
2. Ports: exact signed distance (mesh triangles and analytic primitives, not the field)
   at every port is at least the tube radius (diameter/2 + clearance) of every task using
   it, and the first 60 mm along the port direction are free at that radius (exact,
   sampled every 0.5 mm up to 200 mm); prints the two nearest parts.
3. Field: the collision field against exact distances at random points near surfaces;
   fails on a point inside an obstacle that the field calls free; reports the largest
   amount by which the field overestimates the exact distance within 60 mm and the
   deepest collision at each task's tube radius that the field misses.
4. Straight lines: what the segment between each task's ports hits (reported).
5. With ``--routes``: the search reference route of every task (``fpro.search``,
   the same as ``fpro bench --methods search``), re-checked with exact distances at its
   1 mm samples; prints PL, CFI and the smallest exact clearance (mm beyond the tube
   radius); reported, not judged.

Exit status 1 when a check fails.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from fpro.scene import load_scene

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the shared scene_kit
from scene_kit import check_meshes, field_errors, per_obstacle_distance, timed_field

HERE = Path(__file__).resolve().parent
SCENE = HERE / "engine3.yaml"
STUB_MM = 60.0  # a port's tube must run free this far along its direction


def check_ports(scene) -> bool:
    ok = True
    need = {}
    for t in scene.tasks.values():
        for p in (t.start, t.target):
            need[p.name] = max(need.get(p.name, 0.0), t.radius)
    print(
        f"  {'port':<18} {'exact d':>7} {'needs':>5}  {'nearest part':<22} "
        f"{'2nd nearest':<22} {'2nd d':>6}  free run"
    )
    s = np.linspace(0, 200, 401)
    for port in scene.ports.values():
        d_all, names = per_obstacle_distance(scene, port.position[None])
        order = np.argsort(d_all[:, 0])
        d = float(scene.exact_distance(port.position[None])[0])
        r = need.get(port.name, 12.5)
        run = scene.exact_distance(port.position + s[:, None] * port.direction)
        blocked = np.flatnonzero(run < r)
        free = float(s[blocked[0]]) if len(blocked) else float(s[-1])
        good = d >= r and free >= STUB_MM
        ok &= good
        print(
            f"  {port.name:<18} {d:7.1f} {r:5.1f}  {names[order[0]]:<22} "
            f"{names[order[1]]:<22} {d_all[order[1], 0]:6.1f}  {free:6.1f}  "
            f"{'ok' if good else 'FAIL'}"
        )
    return ok


def check_field(scene, field, per_mesh: int = 500, uniform: int = 10000, seed: int = 0) -> bool:
    """Fails on sign errors (inside reads free); overestimates and missed collisions are
    reported, not judged."""
    sign_err, _ = field_errors(scene, field, per_mesh, uniform, seed)
    return sign_err == 0
def report_straight_lines(scene) -> None:
    for name, task in scene.tasks.items():
        a, b = task.start.position, task.target.position
        line = a + np.linspace(0, 1, 400)[:, None] * (b - a)
        d_all, names = per_obstacle_distance(scene, line)
        hits = [names[i] for i in np.flatnonzero(d_all.min(axis=1) < task.radius)]
        print(
            f"  {name:<6} {task.port_distance:7.1f} mm, r {task.radius:g}, "
            f"hits {', '.join(hits) or '-'}"
        )


def report_routes(scene, field) -> None:
    from fpro.search import route_search

    print(f"  {'task':<6} {'search PL':>9} {'CFI':>5} {'min clearance':>13} {'time':>7}")
    for name, task in scene.tasks.items():
        t0 = time.perf_counter()
        route = route_search(scene, name, field=field)
        clear = float((scene.exact_distance(route.centreline.xyz) - task.radius).min())
        print(
            f"  {name:<6} {route.metrics['pl_mm']:9.1f} {route.metrics['cfi']!s:>5} "
            f"{clear:+13.2f} {time.perf_counter() - t0:6.1f}s"
        )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--routes", action="store_true", help="also re-check the search routes")
    args = ap.parse_args()
    scene = load_scene(SCENE)
    print("meshes")
    ok = check_meshes(HERE)
    print("ports (exact distances)")
    ok &= check_ports(scene)
    field = timed_field(scene)
    ok &= check_field(scene, field)
    print("straight lines between the ports (exact)")
    report_straight_lines(scene)
    if args.routes:
        print("search routes (exact re-check)")
        report_routes(scene, field)
    print("ALL OK" if ok else "SOME CHECKS FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
