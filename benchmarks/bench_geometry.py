"""Batched reconstruction throughput of fpro.geometry.frenet.advance_segments.

Prints segment substeps per second (B * n_sub * segments / s) for batch 1, 64 and 4096,
both integrators, with and without per-substep samples, plus the machine and the command.
Run: .venv/bin/python benchmarks/bench_geometry.py [--n-sub 20] [--seconds 1.0]
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time

import numba
import numpy as np

from fpro.geometry.frenet import PARALLEL_MIN_WORK, advance_segments


def batch(rows: int, seed: int = 0) -> tuple[np.ndarray, ...]:
    """Random poses and segments in the paper's ranges (kappa <= 0.01, |tau| <= 0.005)."""
    rng = np.random.default_rng(seed)
    pos = rng.normal(scale=100.0, size=(rows, 3))
    frame = np.broadcast_to(np.eye(3), (rows, 3, 3)).copy()
    k0, k1 = rng.uniform(0.0, 0.01, (2, rows))
    t0, t1 = rng.uniform(-0.005, 0.005, (2, rows))
    length = rng.uniform(1.0, 20.0, rows)
    return pos, frame, k0, k1, t0, t1, length


def throughput(rows: int, n_sub: int, method: str, keep: bool, seconds: float,
               parallel: bool | None = None) -> tuple[float, float]:
    """Substeps per wall second and per CPU second of this process (all its threads),
    chaining segments (each call starts where the last ended)."""
    pos, frame, k0, k1, t0, t1, length = batch(rows)
    advance_segments(pos, frame, k0, k1, t0, t1, length, n_sub, method, keep, parallel)  # warm
    calls, start, cpu = 0, time.perf_counter(), time.process_time()
    while True:
        res = advance_segments(pos, frame, k0, k1, t0, t1, length, n_sub, method, keep, parallel)
        pos, frame = res.position, res.frame
        calls += 1
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            work = rows * n_sub * calls
            return work / elapsed, work / (time.process_time() - cpu)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-sub", type=int, default=20, help="substeps per segment")
    parser.add_argument("--seconds", type=float, default=1.0, help="time per measurement")
    args = parser.parse_args()
    print(f"command: {' '.join([os.path.basename(sys.executable), *sys.argv])}")
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"numba {numba.__version__}, {numba.get_num_threads()} threads")
    print(f"n_sub = {args.n_sub} substeps per segment; million substeps per wall second and "
          "per CPU second of this process")
    print(f"load average before: {os.getloadavg()[0]:.2f}")
    print(f"{'batch':>6} {'method':>7} {'samples':>8} {'threads':>8} {'M/s wall':>9} "
          f"{'M/CPU-s':>8}")
    cases = [(rows, None) for rows in (1, 64, 4096)] + [(4096, False)]
    for rows, parallel in cases:
        threaded = rows * args.n_sub >= PARALLEL_MIN_WORK if parallel is None else parallel
        threads = numba.get_num_threads() if threaded else 1
        for method in ("magnus", "rk4"):
            for keep in (True, False):
                rate, cpu_rate = throughput(rows, args.n_sub, method, keep, args.seconds,
                                            parallel)
                print(f"{rows:>6} {method:>7} {'kept' if keep else 'no':>8} {threads:>8} "
                      f"{rate / 1e6:>9.2f} {cpu_rate / 1e6:>8.2f}")
    print(f"load average after: {os.getloadavg()[0]:.2f} (other processes share the cores)")
    print(f"threading layer {numba.threading_layer()}, OMP_WAIT_POLICY="
          f"{os.environ.get('OMP_WAIT_POLICY', '(unset)')}; on a loaded machine waiting OpenMP "
          "threads spin: compare M/CPU-s of the threaded and single-thread rows")


if __name__ == "__main__":
    main()
