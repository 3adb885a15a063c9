"""Training throughput of FPRO-PPO end to end, and of SB3 PPO on the same environment.

Prints env-steps/s of ``fpro.agents.train`` (rollouts, updates, evaluation, logs and
checkpoints included; numba compilation excluded by a warm-up run) and, measured in the
same process on the same task, of Stable-Baselines3 PPO through ``fpro.env.sb3``, as a
ratio. ``--minibatch`` takes several sizes to measure the effect of Table 1's 64 against
the default; ``--threads`` several torch thread counts.

    .venv/bin/python benchmarks/bench_train.py --scene simple --pipe S-1 --steps 262144
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
import tempfile
import time


def run_fpro(args: argparse.Namespace, minibatch: int, threads: int, steps: int) -> dict:
    from fpro.agents import PPOConfig, train

    config = PPOConfig.for_algo(
        args.algo, total_steps=steps, num_envs=args.num_envs, minibatch_size=minibatch,
        torch_threads=threads, seed=args.seed,
    )  # fmt: skip
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        result = train(args.scene, args.pipe, config, out, progress=False)
        wall = time.perf_counter() - start
    return {"steps": result.steps, "wall_s": wall, "steps_per_s": result.steps / wall,
            "best": result.best, "updates": result.updates}  # fmt: skip


def run_sb3(args: argparse.Namespace, threads: int) -> dict | None:
    """SB3 PPO on ``fpro.env.sb3``'s VecEnv with fpro's settings (nets, batch, epochs, ...)."""
    import torch
    from stable_baselines3 import PPO

    from fpro.agents import PPOConfig
    from fpro.env.sb3 import SB3RoutingVecEnv

    c = PPOConfig(num_envs=args.num_envs, minibatch_size=args.sb3_minibatch)
    torch.set_num_threads(threads)
    venv = SB3RoutingVecEnv(args.scene, args.pipe, num_envs=c.num_envs, seed=args.seed)
    model = PPO(
        "MlpPolicy", venv, n_steps=c.rollout_steps, batch_size=c.minibatch_size,
        n_epochs=c.update_epochs, learning_rate=c.learning_rate, gamma=c.gamma,
        gae_lambda=c.gae_lambda, clip_range=c.clip_coef, max_grad_norm=c.max_grad_norm,
        seed=args.seed, device="cpu", verbose=0,
        policy_kwargs={"net_arch": list(c.hidden_sizes), "activation_fn": torch.nn.Tanh,
                       "log_std_init": c.init_log_std},
    )  # fmt: skip
    model.learn(args.num_envs * 64)  # warm-up: compilation, first allocations
    start = time.perf_counter()
    model.learn(args.sb3_steps, reset_num_timesteps=False)
    wall = time.perf_counter() - start
    return {"steps": args.sb3_steps, "wall_s": wall, "steps_per_s": args.sb3_steps / wall}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="simple")
    parser.add_argument("--pipe", default="S-1")
    parser.add_argument("--algo", default="fpro")
    parser.add_argument("--steps", type=int, default=262_144)
    parser.add_argument("--num-envs", type=int, default=256)
    parser.add_argument("--minibatch", type=int, nargs="+", default=[4096])
    parser.add_argument("--threads", type=int, nargs="+", default=[1])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--sb3-steps", type=int, default=65_536, help="0 skips SB3")
    parser.add_argument("--sb3-minibatch", type=int, default=4096)
    args = parser.parse_args()

    print(f"command: {shlex.join([sys.executable, *sys.argv])}")
    print(f"cores: {os.cpu_count()}  (load average {os.getloadavg()[0]:.2f} at start)")
    run_fpro(args, args.minibatch[0], args.threads[0], args.num_envs * 64)  # warm-up
    fpro_rate = None
    for threads in args.threads:
        for minibatch in args.minibatch:
            r = run_fpro(args, minibatch, threads, args.steps)
            best = r["best"]
            print(
                f"fpro PPO {args.scene}/{args.pipe} {args.algo} B={args.num_envs} "
                f"minibatch={minibatch} threads={threads}: {r['steps_per_s']:,.0f} env-steps/s "
                f"({r['steps']:,} steps, {r['updates']} updates, {r['wall_s']:.1f} s); best "
                f"eval return {best['return']:.2f}, l_align {best['l_align']:.3f}, "
                f"success {best['success']:.2f}"
            )
            fpro_rate = fpro_rate or r["steps_per_s"]
    if args.sb3_steps > 0:
        sb3 = run_sb3(args, args.threads[0])
        if sb3 is not None and fpro_rate is not None:
            print(
                f"SB3 PPO {args.scene}/{args.pipe} B={args.num_envs} minibatch="
                f"{args.sb3_minibatch}: {sb3['steps_per_s']:,.0f} env-steps/s "
                f"({sb3['steps']:,} steps, {sb3['wall_s']:.1f} s); fpro/SB3 = "
                f"{fpro_rate / sb3['steps_per_s']:.1f}x"
            )
    print(f"load average at end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
