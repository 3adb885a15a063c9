"""Whole-engine layout against independent routing (docs/layout.md): delivered count, pairwise
minimum surface gaps (exact tube geometry), each pipe's PL in the layout against its
independent route, wall time of both.

    .venv/bin/python benchmarks/bench_layout.py --scene aeroengine --method search
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
import time


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="aeroengine")
    parser.add_argument("--method", default="search", choices=("auto", "policy", "search"))
    parser.add_argument("--out", help="also write layout.json and layout.stl here")
    args = parser.parse_args()

    from fpro.layout import gap_report, gap_table, is_delivered, pairwise_gaps, route_layout
    from fpro.layout.output import write_layout
    from fpro.route import find_policy, route_pipe
    from fpro.scene import load_field, load_scene

    print("command:", " ".join(shlex.quote(a) for a in [sys.executable, *sys.argv]))
    print(f"cores: {os.cpu_count()}  (load average {os.getloadavg()[0]:.2f} at start)")
    scene = load_scene(args.scene)
    field = load_field(scene)
    names = list(scene.tasks)
    files = {n: None if args.method == "search" else
             find_policy(None, scene.name, n, required=args.method == "policy")
             for n in names}  # fmt: skip

    tick = time.perf_counter()
    independent = {n: route_pipe(scene, n, files[n], field, method=args.method) for n in names}
    independent_wall = time.perf_counter() - tick
    ind_gaps = pairwise_gaps({n: r.path for n, r in independent.items()})
    clearance = scene.spec.pipe_clearance
    conflicted = {n for pair, gap in ind_gaps.items() if gap < clearance for n in pair}

    tick = time.perf_counter()
    result = route_layout(scene, names, field, policy_files=files, method=args.method,
                          log=lambda line: print("  " + line, flush=True))  # fmt: skip
    layout_wall = time.perf_counter() - tick
    gaps, required = gap_report(result)
    if args.out:
        write_layout(args.out, result, gaps, required)

    print(f"\norder (longest port distance first): {', '.join(result.order)}")
    print("| pipe | independent PL | delivered alone | in a conflict | layout PL | ratio | "
          "delivered | re-routed |")
    print("|---|---|---|---|---|---|---|---|")
    for n in names:
        ind, lay = independent[n], result.routed.get(n)
        lay_pl = lay.path.length if lay is not None else float("nan")
        print(f"| {n} | {ind.path.length:.0f} | {'yes' if is_delivered(ind) else 'no'} | "
              f"{'yes' if n in conflicted else 'no'} | {lay_pl:.0f} | "
              f"{lay_pl / ind.path.length:.3f} | {'yes' if n in result.delivered else '**no**'}"
              f" | {'yes' if n in result.rerouted else 'no'} |")
    held = [g for (a, b), g in gaps.items() if a in result.delivered and b in result.delivered]
    print(f"\nindependent: {sum(is_delivered(r) for r in independent.values())}/{len(names)} "
          f"delivered, min pairwise gap {min(ind_gaps.values()):.2f} mm, "
          f"{sum(g < clearance for g in ind_gaps.values())} pair(s) below {clearance:g} mm; "
          f"wall {independent_wall:.0f} s")
    print(f"layout: {len(result.delivered)}/{len(names)} delivered, min pairwise gap "
          f"{min(held) if held else float('nan'):.2f} mm, "
          f"{sum(g < required[p] for p, g in gaps.items())} pair(s) below their gap; "
          f"re-routed {result.rerouted or 'none'}; rip-ups {len(result.ripups)}; "
          f"failures {result.failures or 'none'}; wall {layout_wall:.0f} s "
          f"({layout_wall / independent_wall:.2f}x independent)")
    print("\nlayout pairwise gaps (exact tube geometry):")
    print(gap_table(gaps, required))
    print("\nindependent pairwise gaps:")
    print(gap_table(ind_gaps, dict.fromkeys(ind_gaps, clearance)))
    print(f"load average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
