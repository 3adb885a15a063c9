"""Delivered pipes of ``fpro route``: per pipe, which seed won, PL before and after, the
ratio to the lattice-search reference, the time, and whether it closed collision-free.

    .venv/bin/python benchmarks/bench_route.py --scene aeroengine --method auto
    .venv/bin/python benchmarks/bench_route.py --scene benchmarks/scenes/engine2/engine2.yaml \\
        --method search
    .venv/bin/python benchmarks/bench_route.py --random 15 --method search  # 30 tasks

With ``--random N`` the scenes are ``fpro.scene.generate.random_scene(seed)`` for seeds
0..N-1 with two tasks each (a task whose ports have no lattice route counts as not
delivered).
"""

from __future__ import annotations

import argparse
import os
import shlex
import statistics
import sys
import time


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="aeroengine")
    parser.add_argument("--method", default="auto", choices=("auto", "policy", "search"))
    parser.add_argument("--pipes", nargs="*", help="tasks (default: all)")
    parser.add_argument("--random", type=int, default=0, help="N seeded random scenes instead")
    parser.add_argument("--free-space", action="store_true",
                        help="also the shortest pipe found with no obstacles (slow: minutes)")
    args = parser.parse_args()

    from fpro.errors import FproError
    from fpro.scene import load_field, load_scene
    from fpro.scene.generate import random_scene

    print("command:", " ".join(shlex.quote(a) for a in [sys.executable, *sys.argv]))
    print(f"cores: {os.cpu_count()}  (load average {os.getloadavg()[0]:.2f} at start)")
    if args.random:
        scenes = [random_scene(seed) for seed in range(args.random)]
    else:
        scenes = [load_scene(args.scene)]
    rows: list[tuple[bool, float, float]] = []
    for scene in scenes:
        field = load_field(scene)
        names = args.pipes or list(scene.tasks)
        for name in names:
            try:
                rows.append(_route_one(scene, name, field, args.method, len(rows) == 0,
                                       args.free_space))
            except FproError as exc:
                print(f"{scene.name}/{name}: not delivered: {exc}", flush=True)
                rows.append((False, float("nan"), float("nan")))
    _summary(rows)
    print(f"load average at end {os.getloadavg()[0]:.2f}")


def _route_one(scene, name: str, field, method: str, header: bool,
               free_space: bool) -> tuple[bool, float, float]:  # fmt: skip
    from fpro.refine import shortest_free_space
    from fpro.route import find_policy, route_pipe
    from fpro.search import route_search

    if header:
        print(f"{'pipe':<14}{'seed':>13}{'seed PL':>9}{'closed PL':>10}{'PL':>8}{'search':>8}"
              f"{'ratio':>7}{'free':>7}{'ratio':>7}{'closed':>7}{'CFI':>5}{'MVR%':>6}"
              f"{'time s':>8}")  # fmt: skip
    policy = None
    if method != "search":
        policy = find_policy(None, scene.name, name, required=method == "policy")
    tick = time.perf_counter()
    routed = route_pipe(scene, name, policy, field, method=method)
    wall = time.perf_counter() - tick
    m = routed.metrics()
    reference = route_search(scene, name, field=field).metrics["pl_mm"]
    task = scene.tasks[name]
    free = float("nan")
    if free_space:
        free = shortest_free_space(
            task.start.position, task.start.direction, task.target.position,
            task.target.direction, task.diameter, scene.manufacturing.limits,
            machine=scene.manufacturing.machine).length_mm  # fmt: skip
    ok = bool(m["closed"] and m["collision_free"])
    ratio = m["pl_mm"] / reference
    label = f"{scene.name}/{name}" if scene.name.startswith("random") else name
    print(f"{label:<14}{m['policy_seed']:>13}{m['policy_seed_pl_mm']:>9.0f}"
          f"{m['policy_closed_pl_mm']:>10.0f}{m['pl_mm']:>8.0f}{reference:>8.0f}"
          f"{ratio:>7.2f}{free:>7.0f}{m['pl_mm'] / free:>7.2f}{'yes' if m['closed'] else 'NO':>7}"
          f"{'yes' if m['collision_free'] else 'no':>5}{m['mvr_percent']:>6.1f}{wall:>8.1f}",
          flush=True)  # fmt: skip
    return ok, ratio, wall


def _summary(rows: list[tuple[bool, float, float]]) -> None:
    delivered = [r for r in rows if r[0]]
    ratios = [r[1] for r in delivered]
    times = [r[2] for r in rows if r[2] == r[2]]
    mean = statistics.mean(ratios) if ratios else float("nan")
    print(f"\ndelivered {len(delivered)}/{len(rows)}; ratio to search mean {mean:.3f}, max "
          f"{max(ratios) if ratios else float('nan'):.3f}; median time "
          f"{statistics.median(times) if times else float('nan'):.1f} s")


if __name__ == "__main__":
    main()
