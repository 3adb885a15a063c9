"""Speed of the collision field of the built-in aeroengine (prints figures; not a test).

    .venv/bin/python benchmarks/bench_field.py [--points 4000000] [--repeat 5]

Reports the build time of the field, the cached load time, batched point queries per
second (random points and pipe-like coherent samples, one big batch and small batches as
one environment step sends them) and ray casts per second (26 directions, 200 mm range).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time

import numba
import numpy as np

from fpro.scene import load_field, load_scene


def _best(fn, repeat: int) -> tuple[float, float]:
    """Best wall time and best process CPU time of ``repeat`` calls (after a warm-up call),
    seconds. On a shared machine the wall time includes waiting for a core; the CPU time
    does not (summed over threads)."""
    fn()
    walls, cpus = [], []
    for _ in range(repeat):
        c0, t0 = time.process_time(), time.perf_counter()
        fn()
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    return min(walls), min(cpus)


def _rate(n: int, wall: float, cpu: float, unit: str = "M points/s") -> str:
    return f"{n / wall / 1e6:.1f} {unit} wall, {n / cpu / 1e6:.1f} {unit} per busy core"


def _pipe_like(rng: np.random.Generator, lo, hi, n: int, per: int = 200) -> np.ndarray:
    """Samples 2 mm apart along random smooth 400 mm curves inside the bounds, as a batch of
    routing environments sends them."""
    m = max(1, n // per)
    start = rng.uniform(lo + 250, hi - 250, size=(m, 1, 3))
    turn = np.cumsum(rng.normal(scale=0.05, size=(m, per, 3)), axis=1)
    direction = rng.normal(size=(m, 1, 3)) + turn
    direction /= np.linalg.norm(direction, axis=2, keepdims=True)
    return (start + 2.0 * np.cumsum(direction, axis=1)).reshape(-1, 3)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=4_000_000)
    ap.add_argument("--rays-points", type=int, default=20_000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()

    print(f"command: {' '.join([os.path.basename(sys.executable), *sys.argv])}")
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, load average "
        f"{os.getloadavg()[0]:.1f} (other processes share the cores), numba "
        f"{numba.__version__} with {numba.get_num_threads()} threads"
    )

    scene = load_scene("aeroengine")
    load_field("simple", cache_dir=tempfile.mkdtemp())  # compile / load compiled kernels
    with tempfile.TemporaryDirectory() as cache:
        t0 = time.perf_counter()
        field = load_field(scene, cache_dir=cache)
        build = time.perf_counter() - t0
        t0 = time.perf_counter()
        cached = load_field(scene, cache_dir=cache)
        load = time.perf_counter() - t0
        assert cached.from_cache
    print(
        f"field: {'x'.join(map(str, field.shape))} nodes at {field.spacing.max():g} mm, "
        f"{field.memory_mb:.1f} MB"
    )
    print(f"build (no cache, incl. writing it): {build:.2f} s")
    print(f"cached load: {load:.3f} s")

    rng = np.random.default_rng(0)
    lo, hi = field.lo, field.hi
    batches = {
        "pipe-like samples": _pipe_like(rng, lo, hi, args.points),
        "uniform random points": rng.uniform(lo, hi, size=(args.points, 3)),
    }
    for label, pts in batches.items():
        n = len(pts)
        timing = _best(lambda p=pts: field.distance(p), args.repeat)
        print(f"distance, {label}, one batch of {n:,}: {_rate(n, *timing)}")
        timing = _best(lambda p=pts: field.collides(p, 12.5), args.repeat)
        print(f"collides, {label}, one batch of {n:,}: {_rate(n, *timing)}")
    small = batches["pipe-like samples"][:4096]
    calls = 500
    wall, cpu = _best(lambda: [field.collides(small, 12.5) for _ in range(calls)], args.repeat)
    print(
        f"collides, pipe-like, {calls} calls of {len(small):,} points: "
        f"{_rate(calls * len(small), wall, cpu)} ({wall / calls * 1e6:.0f} us per call)"
    )

    origins = batches["pipe-like samples"][:: max(1, args.points // args.rays_points)]
    wall, cpu = _best(lambda: field.ray_distances(origins), args.repeat)
    print(
        f"ray_distances, {len(origins):,} points x 26 directions, 200 mm range: "
        f"{_rate(len(origins) * 26, wall, cpu, 'M rays/s')}"
    )


if __name__ == "__main__":
    main()
