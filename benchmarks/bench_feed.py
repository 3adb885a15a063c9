"""Machine programs within the axis limits: program time and peak axis load per feed.

    .venv/bin/fpro route --scene aeroengine --all --method search --out out/aero
    .venv/bin/python benchmarks/bench_feed.py out/aero/*/path.json

For every path and feed v_z (1.5-50 mm/s) it prints the program time against the
constant-feed time of Eq. (10), the largest axis load (speed / limit, or
sqrt(acceleration / limit); <= 1 is within the limits) with and without the feed
schedule, and the peak B-axis speed.
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys

FEEDS = (1.5, 5.0, 10.0, 20.0, 50.0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="+", help="path.json files")
    args = parser.parse_args()

    from fpro.geometry.path import PipePath
    from fpro.manufacturing.feed import excess
    from fpro.manufacturing.params import BendLimits, MachineParams
    from fpro.manufacturing.program import build_program

    print("command:", " ".join(shlex.quote(a) for a in [sys.executable, *sys.argv]))
    print(f"cores: {os.cpu_count()}")
    print(f"{'path':<12}{'v_z':>6}{'t const s':>11}{'t sched s':>11}{'load const':>12}"
          f"{'load sched':>12}{'B peak deg/s':>14}")  # fmt: skip
    for file in args.paths:
        path = PipePath.load(file)
        for feed in FEEDS:
            params = MachineParams(v_z_mm_s=feed)
            program = build_program(path, params, BendLimits())
            traj = program.trajectory
            constant = traj.z / feed
            axes = {a: program.positions[a] for a in ("x", "y", "a", "b")}
            load_constant = float(excess(constant, axes, params.axes).max())
            peak_b = program.peaks()["velocity"]["b_deg_s"]
            print(f"{path.name or file:<12}{feed:>6.1f}{constant[-1]:>11.1f}{program.t[-1]:>11.1f}"
                  f"{load_constant:>12.2f}{program.axis_limit_ratio:>12.3f}{peak_b:>14.2f}",
                  flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
