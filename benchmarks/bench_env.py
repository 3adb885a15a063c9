"""Throughput of the routing environment: env steps per second.

Measures, on one task with uniform random actions (seeded; early-training behaviour,
with frequent collisions and autoresets):

- the batched core ``BatchedRoutingCore.step`` at several batch sizes (default 1, 64,
  1024, 4096), 20 samples per segment and 26 rays, with the time split over its parts
  (geometry, field collisions, field rays, the env's own kernels and Python);
- the single Gymnasium env (raw, and as ``gymnasium.make`` wraps it);
- the Stable-Baselines3 adapter;
- peak memory (tracemalloc peak of the step loop, and the process's max RSS) at the
  largest batch.

Prints the machine (cores, numba threads, load average) and the command. A benchmark,
never a test: ``.venv/bin/python benchmarks/bench_env.py [--threads 1] [--seconds 3]``.
"""

from __future__ import annotations

import argparse
import collections
import os
import platform
import resource
import sys
import time
import tracemalloc
from collections.abc import Callable
from typing import Any

import numba
import numpy as np

import fpro.env.core as core_module
from fpro.env.config import EnvConfig
from fpro.env.core import BatchedRoutingCore
from fpro.scene import load_field, load_scene


class Timer:
    """Accumulates the time spent in wrapped functions (one perf_counter pair a call)."""

    def __init__(self) -> None:
        self.total: dict[str, float] = collections.defaultdict(float)

    def wrap(self, owner: Any, name: str, label: str) -> None:
        fn = getattr(owner, name)

        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            out = fn(*args, **kwargs)
            self.total[label] += time.perf_counter() - t0
            return out

        setattr(owner, name, timed)


def run_for(seconds: float, step: Callable[[int], Any]) -> tuple[int, float]:
    """Call ``step(k)`` for about ``seconds``; returns (calls, elapsed)."""
    n, t0 = 0, time.perf_counter()
    while True:
        step(n)
        n += 1
        elapsed = time.perf_counter() - t0
        if elapsed >= seconds:
            return n, elapsed


def random_actions(b: int, n: int = 64, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1, 1, (n, b, 4)).astype(np.float32)


def bench_core(scene: Any, field: Any, pipe: str, b: int, seconds: float,
               breakdown: bool) -> dict[str, Any]:  # fmt: skip
    core = BatchedRoutingCore(scene, pipe, b, EnvConfig(), seed=0, field=field)
    acts = random_actions(b)
    for k in range(3):
        core.step(acts[k])
    timer = Timer()
    if breakdown:
        timer.wrap(core_module, "advance_segments", "geometry advance_segments")
        timer.wrap(core.field, "collides", "field collides")
        timer.wrap(core.field, "ray_distances", "field ray_distances")
    n, dt = run_for(seconds, lambda k: core.step(acts[k % len(acts)]))
    return {"steps_per_s": n * b / dt, "us_per_call": dt / n * 1e6, "calls": n,
            "parts": {k: v / n * 1e6 for k, v in timer.total.items()}}  # fmt: skip


def bench_memory(scene: Any, field: Any, pipe: str, b: int, steps: int) -> float:
    core = BatchedRoutingCore(scene, pipe, b, EnvConfig(), seed=0, field=field)
    acts = random_actions(b, 8)
    core.step(acts[0])
    tracemalloc.start()
    for k in range(steps):
        core.step(acts[k % len(acts)])
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak / 2**20


def bench_gym(scene: Any, field: Any, pipe: str, seconds: float, wrapped: bool) -> float:
    import gymnasium as gym

    import fpro.env
    from fpro.env.gym import FrenetRoutingEnv

    if wrapped:
        env = gym.make(fpro.env.ENV_ID, scene=scene, pipe=pipe, field=field)
    else:
        env = FrenetRoutingEnv(scene, pipe, field=field)
    env.reset(seed=0)
    acts = random_actions(1)[:, 0]

    def step(k: int) -> None:
        _, _, terminated, truncated, _ = env.step(acts[k % len(acts)])
        if terminated or truncated:
            env.reset()

    n, dt = run_for(seconds, step)
    return n / dt


def bench_sb3(scene: Any, field: Any, pipe: str, b: int, seconds: float) -> float:
    from fpro.env.sb3 import SB3RoutingVecEnv

    venv = SB3RoutingVecEnv(scene, pipe, b, seed=0, field=field)
    venv.reset()
    acts = random_actions(b)
    n, dt = run_for(seconds, lambda k: venv.step(acts[k % len(acts)]))
    return n * b / dt


def reward_terms(scene: Any, field: Any, pipe: str, b: int, steps: int) -> dict[str, Any]:
    """Mean and largest |weighted term| per step of each reward term (random actions)."""
    from fpro.env.reward import TERMS

    cfg = EnvConfig()
    w = cfg.reward
    weights = np.array([w.w_dist, w.w_angle, w.w_len, w.w_obs, w.w_manuf, 1.0, 1.0])
    core = BatchedRoutingCore(scene, pipe, b, cfg, seed=0, field=field)
    acts = random_actions(b, steps, seed=1)
    weighted = []
    for k in range(steps):
        core.step(acts[k])
        weighted.append(np.abs(core.last_terms * weights))
    a = np.concatenate(weighted)
    return {name: (a[:, i].mean(), a[:, i].max()) for i, name in enumerate(TERMS)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scene", default="aeroengine")
    parser.add_argument("--pipe", default="Pipe-1")
    parser.add_argument("--batches", default="1,64,1024,4096")
    parser.add_argument("--seconds", type=float, default=3.0, help="per measurement")
    parser.add_argument("--threads", type=int, default=None, help="numba threads")
    args = parser.parse_args()
    if args.threads is not None:
        numba.set_num_threads(args.threads)
    batches = [int(x) for x in args.batches.split(",")]

    print(f"command: {' '.join([os.path.basename(sys.executable), *sys.argv])}")
    print(f"machine: {os.cpu_count()} cores ({platform.processor() or platform.machine()}), "
          f"numba threads {numba.get_num_threads()} ({numba.threading_layer()}), "
          f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")  # fmt: skip
    scene = load_scene(args.scene)
    field = load_field(scene)
    cfg = EnvConfig()
    print(f"scene {args.scene} / {args.pipe}: field {field.shape} at "
          f"{field.spacing.min():g} mm; N = {cfg.n_samples} samples per segment, 26 rays "
          f"to {cfg.ray_range_mm:g} mm; random actions")  # fmt: skip
    print()
    print(f"{'batched core':>14} {'env-steps/s':>14} {'us/call':>10}   parts (us/call)")
    for b in batches:
        r = bench_core(scene, field, args.pipe, b, args.seconds, breakdown=True)
        parts = dict(r["parts"])
        parts["env (kernels, python)"] = r["us_per_call"] - sum(parts.values())
        text = ", ".join(f"{k} {v:.1f}" for k, v in parts.items())
        print(f"{'B = ' + str(b):>14} {r['steps_per_s']:14,.0f} {r['us_per_call']:10.1f}   {text}")
    print()
    for wrapped in (False, True):
        label = "gymnasium.make env" if wrapped else "FrenetRoutingEnv"
        rate = bench_gym(scene, field, args.pipe, args.seconds, wrapped)
        print(f"{label:>24}: {rate:12,.0f} steps/s")
    b_sb3 = 1024 if 1024 in batches else batches[-1]
    rate = bench_sb3(scene, field, args.pipe, b_sb3, args.seconds)
    print(f"{'SB3RoutingVecEnv B=' + str(b_sb3):>24}: {rate:12,.0f} steps/s")
    print()
    terms = reward_terms(scene, field, args.pipe, 256, 64)
    print(
        "reward per step, |weight x term| over 256 x 64 random-action steps (mean / max): "
        + ", ".join(f"{k} {m:.3g} / {x:.3g}" for k, (m, x) in terms.items())
    )
    print()
    b_mem = max(batches)
    peak = bench_memory(scene, field, args.pipe, b_mem, steps=20)
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(
        f"memory at B = {b_mem}: step-loop allocation peak {peak:.1f} MiB (tracemalloc), "
        f"process max RSS {rss:.0f} MiB (field {field.memory_mb:.1f} MiB)"
    )


if __name__ == "__main__":
    main()
