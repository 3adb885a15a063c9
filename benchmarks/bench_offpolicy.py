"""SAC and TD3 (``fpro.methods.sb3``) at several update ratios: speed and what they learn.

Runs the comparison method exactly as ``fpro bench`` does (SB3's algorithm, fpro's
environment, the best-policy callback, the raw and the refined metrics) on one task and
budget, once per configuration and algorithm, and prints env-steps/s of training
(``MethodResult.wall_s``: ``model.learn`` alone) beside the raw route's l_align, end
errors, collision-freedom and success, so that a faster ratio is never reported without
what it costs. Configurations are ``name:n_envs/gradient_steps`` (SB3's ``train_freq`` = 1
vector step): ``sb3:1/1`` is SB3's default of one gradient step per environment step.

A benchmark, never a test:
``.venv/bin/python benchmarks/bench_offpolicy.py --scene aeroengine --pipe Pipe-1
--steps 100000 --configs sb3:1/1,old:16/2,new:64/2``
"""

from __future__ import annotations

import os

# Before torch loads (as fpro.agents does): busy-waiting OpenMP threads starve 2 cores.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import argparse
import shlex
import sys
import tempfile
from pathlib import Path


def parse_configs(text: str) -> list[tuple[str, int, int]]:
    """``name:n_envs/gradient_steps,...`` -> [(name, n_envs, gradient_steps)]."""
    out = []
    for item in text.split(","):
        name, ratio = item.split(":")
        n_envs, steps = ratio.split("/")
        out.append((name, int(n_envs), int(steps)))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="aeroengine")
    parser.add_argument("--pipe", default="Pipe-1")
    parser.add_argument("--algos", default="sac,td3")
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--configs", default="sb3:1/1,old:16/2,new:64/2")
    args = parser.parse_args()

    from fpro.methods.sb3 import SB3Config, SB3Method
    from fpro.scene import load_scene

    scene = load_scene(args.scene)
    print("command:", shlex.join([sys.executable, *sys.argv]))
    print(f"cores: {os.cpu_count()}; NUMBA_NUM_THREADS="
          f"{os.environ.get('NUMBA_NUM_THREADS', 'unset')}; one torch thread")
    print("| algo | config | envs / grad steps | env steps per grad step | env-steps/s | "
          "train s | raw l_align | end mm | end deg | CFI | success | refined | load |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for algo in args.algos.split(","):
        for name, n_envs, grad in parse_configs(args.configs):
            config = SB3Config(n_envs=n_envs, gradient_steps=grad)
            load = os.getloadavg()[0]
            with tempfile.TemporaryDirectory() as out:
                r = SB3Method(algo, config)(scene, args.pipe, args.seed, args.steps, Path(out))
            m, ref = r.metrics, r.refined or {}
            refined = (f"closed, {ref['pl_mm']:.0f} mm" if ref.get("closed") else "not closed")
            print(f"| {algo} | {name} | {n_envs} / {grad} | {n_envs / grad:g} | "
                  f"{r.steps / r.wall_s:,.0f} | {r.wall_s:.0f} | {m['l_align']:.3f} | "
                  f"{m['end_position_error_mm']:.1f} | {m['end_angle_error_deg']:.1f} | "
                  f"{'yes' if m['cfi'] else 'no'} | {'yes' if m['success'] else 'no'} | "
                  f"{refined} | {load:.2f} |", flush=True)


if __name__ == "__main__":
    main()
