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


def _best(fn, repeat: int) -> float:
    """Best wall time of ``repeat`` calls (after one warm-up call), seconds."""
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def _pipe_like(rng: np.random.Generator, lo, hi, n: int, step: float = 2.0) -> np.ndarray:
    """Samples along random smooth curves, ``step`` mm apart, as a routing batch sends them."""
    per = 1000
    m = max(1, n // per)
    start = rng.uniform(lo + 100, hi - 100, size=(m, 1, 3))
    turn = np.cumsum(rng.normal(scale=0.05, size=(m, per, 3)), axis=1)
    direction = rng.normal(size=(m, 1, 3)) + turn
    direction /= np.linalg.norm(direction, axis=2, keepdims=True)
    return (start + step * np.cumsum(direction, axis=1)).reshape(-1, 3)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=4_000_000)
    ap.add_argument("--rays-points", type=int, default=20_000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()

    print(f"command: {' '.join([os.path.basename(sys.executable), *sys.argv])}")
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"numba {numba.__version__} with {numba.get_num_threads()} threads "
        f"({numba.threading_layer() if hasattr(numba, 'threading_layer') else '?'})"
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
        "random points": rng.uniform(lo, hi, size=(args.points, 3)),
        "pipe-like samples": _pipe_like(rng, lo, hi, args.points),
    }
    for label, pts in batches.items():
        t = _best(lambda pts=pts: field.distance(pts), args.repeat)
        print(f"distance, {label}, one batch of {len(pts):,}: {len(pts) / t / 1e6:.1f} M points/s")
        t = _best(lambda pts=pts: field.collides(pts, 12.5), args.repeat)
        print(f"collides, {label}, one batch of {len(pts):,}: {len(pts) / t / 1e6:.1f} M points/s")
    small = batches["pipe-like samples"][:1024]
    calls = 2000
    t = _best(lambda: [field.collides(small, 12.5) for _ in range(calls)], 3)
    print(
        f"collides, pipe-like, {calls} calls of 1,024 points: "
        f"{calls * 1024 / t / 1e6:.1f} M points/s ({t / calls * 1e6:.1f} us per call)"
    )

    origins = batches["pipe-like samples"][: args.rays_points]
    t = _best(lambda: field.ray_distances(origins), args.repeat)
    n = len(origins) * 26
    print(
        f"ray_distances, {len(origins):,} points x 26 directions, 200 mm range: "
        f"{n / t / 1e6:.2f} M rays/s ({len(origins) / t / 1e3:.0f} k observations/s)"
    )


if __name__ == "__main__":
    main()
