"""Scale-out of ``fpro bench``: wall time of one small bench with 1 and with 2 workers.

Runs the same bench (default: SLPR and SAC on the simple scene's pipes, seeds 0 and 1,
10,000 steps per run) into fresh store folders, alternating 1 worker (the sequential
path) and 2 (Ray tasks on a local Ray the command starts), back to back, ``--repeats``
times; prints the load average before each run, each wall time, the speed-up of the
medians, and whether every run's numbers are the same in all stores (wall times aside).

A benchmark, never a test; needs the dist extra:
``.venv/bin/python benchmarks/bench_scale_out.py [--repeats 2] [--steps 10000]``.
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TIMING_COLUMNS = ("wall_s", "refine_wall_s")


def _rows(store: Path) -> list[dict[str, str]]:
    with open(store / "results.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="simple")
    parser.add_argument("--methods", default="slpr,sac")
    parser.add_argument("--pipes", default=None)
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--steps", type=int, default=10_000)
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    fpro = [sys.executable, "-m", "fpro", "bench", "--scene", args.scene, "--methods",
            args.methods, "--seeds", str(args.seeds), "--steps", str(args.steps),
            "--no-progress", *(["--pipes", args.pipes] if args.pipes else [])]  # fmt: skip
    print(f"machine: {os.cpu_count()} cores, {platform.processor() or platform.machine()}; "
          f"NUMBA_NUM_THREADS={os.environ.get('NUMBA_NUM_THREADS', 'unset')}")
    print("command: " + " ".join(fpro[2:]) + " --out DIR [--workers 2]")
    walls: dict[int, list[float]] = {1: [], 2: []}
    stores: list[Path] = []
    with tempfile.TemporaryDirectory(prefix="fpro-scale-") as tmp:
        for r in range(args.repeats):
            for workers in (1, 2):
                out = Path(tmp) / f"w{workers}-r{r}"
                load = os.getloadavg()
                tick = time.perf_counter()
                done = subprocess.run([*fpro, "--out", str(out), "--workers", str(workers)],
                                      capture_output=True, text=True, check=False)  # fmt: skip
                wall = time.perf_counter() - tick
                if done.returncode != 0:
                    sys.exit(f"workers {workers}: exit {done.returncode}\n{done.stderr}")
                walls[workers].append(wall)
                stores.append(out)
                print(f"repeat {r}, {workers} worker(s): {wall:6.1f} s wall "
                      f"(load average before: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f})")
        same = all(_rows(s) == _rows(stores[0]) for s in stores[1:])
        runs = len(_rows(stores[0]))
    one, two = statistics.median(walls[1]), statistics.median(walls[2])
    print(f"{runs} runs per bench; median wall: 1 worker {one:.1f} s, 2 workers {two:.1f} s; "
          f"speed-up {one / two:.2f}x; every run's numbers identical in all stores: {same}")


if __name__ == "__main__":
    main()
