"""Delivered pipes of ``fpro route``: per pipe, which seed won, PL before and after, the
ratio to the lattice-search reference, the time, and whether it closed collision-free.

    .venv/bin/python benchmarks/bench_route.py --scene aeroengine --method auto
    .venv/bin/python benchmarks/bench_route.py --scene benchmarks/scenes/engine2/engine2.yaml \\
        --method search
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
    args = parser.parse_args()

    from fpro.baselines.search import route_search
    from fpro.route import find_policy, route_pipe
    from fpro.scene import load_field, load_scene

    print("command:", " ".join(shlex.quote(a) for a in [sys.executable, *sys.argv]))
    print(f"cores: {os.cpu_count()}  (load average {os.getloadavg()[0]:.2f} at start)")
    scene = load_scene(args.scene)
    field = load_field(scene)
    names = args.pipes or list(scene.tasks)
    rows = []
    print(f"{'pipe':<8}{'seed':>8}{'seed PL':>9}{'closed PL':>10}{'PL':>8}{'search':>8}"
          f"{'ratio':>7}{'closed':>7}{'CFI':>5}{'MVR%':>6}{'time s':>8}")
    for name in names:
        policy = None
        if args.method != "search":
            policy = find_policy(None, scene.name, name, required=args.method == "policy")
        tick = time.perf_counter()
        routed = route_pipe(scene, name, policy, field, method=args.method)
        wall = time.perf_counter() - tick
        m = routed.metrics()
        reference = route_search(scene, name, field=field).metrics["pl_mm"]
        ok = m["closed"] and m["collision_free"]
        ratio = m["pl_mm"] / reference
        rows.append((ok, ratio, wall))
        print(f"{name:<8}{m['policy_seed']:>8}{m['policy_seed_pl_mm']:>9.0f}"
              f"{m['policy_closed_pl_mm']:>10.0f}{m['pl_mm']:>8.0f}{reference:>8.0f}"
              f"{ratio:>7.2f}{'yes' if m['closed'] else 'NO':>7}"
              f"{'yes' if m['collision_free'] else 'no':>5}{m['mvr_percent']:>6.1f}{wall:>8.1f}",
              flush=True)  # fmt: skip
    delivered = [r for r in rows if r[0]]
    ratios = [r[1] for r in delivered]
    print(f"\ndelivered {len(delivered)}/{len(rows)}; ratio to search mean "
          f"{statistics.mean(ratios) if ratios else float('nan'):.3f}, max "
          f"{max(ratios) if ratios else float('nan'):.3f}; median time "
          f"{statistics.median(r[2] for r in rows):.1f} s")
    print(f"load average at end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
