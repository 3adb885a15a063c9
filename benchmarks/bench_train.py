"""Training throughput of FPRO-PPO end to end, and of SB3 PPO on the same environment.

Prints env-steps/s of ``fpro.agents.train`` (rollouts, updates, evaluation, logs and
checkpoints included; numba compilation excluded by a warm-up run) and, measured in the
same process on the same task, of Stable-Baselines3 PPO through ``fpro.env.sb3``, as a
ratio (alternating runs, medians). ``--minibatch`` takes several sizes to measure the
effect of Table 1's 64 against the default; ``--threads`` several torch thread counts,
``--update-threads`` those of the update alone, ``--epochs`` several update epochs,
``--async-rollout`` the rollout worker off and on, ``--critic-hidden`` the critic's layers.

    .venv/bin/python benchmarks/bench_train.py --scene simple --pipe S-1 --steps 262144
"""

from __future__ import annotations

import os

# Before torch loads (as fpro.agents does): busy-waiting OpenMP threads starve 2 cores.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import argparse
import contextlib
import shlex
import statistics
import sys
import tempfile
import time
from collections.abc import Callable, Iterator

#: The training loop's parts timed in every run: ("module[:Class]", function, label). With
#: the rollout worker the rollout runs in the other process: the loop's wait for it is timed.
PHASES = (
    ("fpro.agents.collectors", "collect_rollout", "collect_rollout"),
    ("fpro.agents.collectors:WorkerRollouts", "next", "wait for the worker's rollout"),
    ("fpro.agents.trainer", "ppo_update", "ppo_update"),
    ("fpro.agents.trainer", "evaluate", "evaluate"),
)


@contextlib.contextmanager
def timed_phases(totals: dict[str, float]) -> Iterator[None]:
    """Add the wall time of each call of PHASES made in this process to ``totals``."""
    import importlib

    def owner(path: str) -> object:
        module, _, cls = path.partition(":")
        found = importlib.import_module(module)
        return getattr(found, cls) if cls else found

    def timed(label: str, fn: Callable) -> Callable:
        def wrapper(*args: object, **kwargs: object) -> object:
            tick = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                totals[label] = totals.get(label, 0.0) + time.perf_counter() - tick

        return wrapper

    originals = [(owner(path), name, label) for path, name, label in PHASES]
    saved = [(obj, name, getattr(obj, name)) for obj, name, _ in originals]
    for (obj, name, label), (_, _, fn) in zip(originals, saved, strict=True):
        setattr(obj, name, timed(label, fn))
    try:
        yield
    finally:
        for obj, name, fn in saved:
            setattr(obj, name, fn)


def run_fpro(args: argparse.Namespace, minibatch: int, threads: int, steps: int,
             update_threads: int | None = None, epochs: int | None = None,
             async_rollout: bool | None = None, critic: str = "default") -> dict:  # fmt: skip
    from fpro.agents import PPOConfig, train

    more: dict[str, object] = {} if epochs is None else {"update_epochs": epochs}
    if critic != "default":
        more["critic_hidden_sizes"] = tuple(int(n) for n in critic.split("x"))
    if async_rollout is not None:
        more["async_rollout"] = async_rollout
    config = PPOConfig.for_algo(
        args.algo, total_steps=steps, num_envs=args.num_envs, minibatch_size=minibatch,
        torch_threads=threads, update_threads=update_threads, seed=args.seed, **more,
    )  # fmt: skip
    phases: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as out, timed_phases(phases):
        start = time.perf_counter()
        result = train(args.scene, args.pipe, config, out, progress=False)
        wall = time.perf_counter() - start
    # result.wall_s: the update loop (rollouts, updates, evaluations, logs, checkpoints);
    # wall: also loading the scene, building the cores and recording the best episode.
    us = {name: 1e6 * t / result.steps for name, t in phases.items()}
    us["rest of the loop"] = 1e6 * result.wall_s / result.steps - sum(us.values())
    return {"steps": result.steps, "wall_s": wall, "steps_per_s": result.steps / wall,
            "loop_steps_per_s": result.steps_per_s, "best": result.best,
            "updates": result.updates, "us_per_step": us}  # fmt: skip


def make_sb3(args: argparse.Namespace, threads: int):
    """SB3 PPO on ``fpro.env.sb3``'s VecEnv with fpro's settings (nets, batch, epochs, ...)."""
    import torch
    from stable_baselines3 import PPO

    from fpro.agents import PPOConfig
    from fpro.env.sb3 import SB3RoutingVecEnv

    torch.set_num_threads(threads)
    venv = SB3RoutingVecEnv(args.scene, args.pipe, num_envs=args.num_envs, seed=args.seed)
    # rollout_steps: the task's horizon, as fpro's trainer resolves it
    c = PPOConfig(num_envs=args.num_envs, minibatch_size=args.minibatch[0]).with_horizon(
        venv.core.max_steps
    )
    model = PPO(
        "MlpPolicy", venv, n_steps=c.rollout_steps, batch_size=c.minibatch_size,
        n_epochs=c.update_epochs, learning_rate=c.learning_rate, gamma=c.gamma,
        gae_lambda=c.gae_lambda, clip_range=c.clip_coef, max_grad_norm=c.max_grad_norm,
        seed=args.seed, device="cpu", verbose=0,
        policy_kwargs={"net_arch": list(c.hidden_sizes), "activation_fn": torch.nn.Tanh,
                       "log_std_init": c.init_log_std},
    )  # fmt: skip
    model.learn(c.batch_size)  # warm-up: compilation, first allocations
    return model


def sb3_rate(model, steps: int) -> float:
    """Env-steps/s of ``model.learn(steps)`` (rollouts and updates, no set-up)."""
    start = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    return steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="simple")
    parser.add_argument("--pipe", default="S-1")
    parser.add_argument("--algo", default="fpro")
    parser.add_argument("--steps", type=int, default=262_144, help="per sweep run; 0 skips")
    parser.add_argument("--num-envs", type=int, default=None, help="default: PPOConfig's")
    parser.add_argument("--minibatch", type=int, nargs="+", default=[1024])
    parser.add_argument("--threads", type=int, nargs="+", default=[1])
    parser.add_argument("--update-threads", type=int, nargs="+", default=[None],
                        help="torch threads of the update (default: --threads)")
    parser.add_argument("--epochs", type=int, nargs="+", default=[None],
                        help="update epochs (default: PPOConfig's)")
    parser.add_argument("--async-rollout", nargs="+", choices=["default", "off", "on"],
                        default=["default"], help="the rollout worker (PPOConfig.async_rollout)")
    parser.add_argument("--critic-hidden", nargs="+", default=["default"],
                        help="the critic's hidden layers, e.g. 64x64 (default: the actor's)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--sb3-steps", type=int, default=131_072, help="per run; 0 skips SB3")
    parser.add_argument("--repeat", type=int, default=3, help="alternating fpro/SB3 runs")
    args = parser.parse_args()
    if args.num_envs is None:
        from fpro.agents import PPOConfig

        args.num_envs = PPOConfig().num_envs

    print(f"command: {shlex.join([sys.executable, *sys.argv])}")
    print(f"cores: {os.cpu_count()}  (load average {os.getloadavg()[0]:.2f} at start); "
          f"OMP_WAIT_POLICY={os.environ.get('OMP_WAIT_POLICY', '(unset)')}, GOMP_SPINCOUNT="
          f"{os.environ.get('GOMP_SPINCOUNT', '(unset)')}, NUMBA_NUM_THREADS="
          f"{os.environ.get('NUMBA_NUM_THREADS', '(unset)')}")  # fmt: skip
    run_fpro(args, args.minibatch[0], args.threads[0], args.num_envs * 64)  # warm-up
    worker = {"default": None, "off": False, "on": True}
    grid = [(t, u, e, m, a, c) for t in args.threads for u in args.update_threads
            for e in args.epochs for m in args.minibatch for a in args.async_rollout
            for c in args.critic_hidden] if args.steps > 0 else []  # fmt: skip
    for threads, update_threads, epochs, minibatch, async_rollout, critic in grid:
        r = run_fpro(args, minibatch, threads, args.steps, update_threads, epochs,
                     worker[async_rollout], critic)  # fmt: skip
        best = r["best"]
        print(
            f"fpro PPO {args.scene}/{args.pipe} {args.algo} B={args.num_envs} "
            f"minibatch={minibatch} epochs={epochs or 'default'} threads={threads} "
            f"update threads={update_threads or threads} rollout worker={async_rollout} "
            f"critic={critic}: "
            f"{r['loop_steps_per_s']:,.0f} "
            f"env-steps/s in the training loop, {r['steps_per_s']:,.0f} with set-up "
            f"({r['steps']:,} steps, {r['updates']} updates, {r['wall_s']:.1f} s); best "
            f"eval return {best['return']:.2f}, l_align {best['l_align']:.3f}, "
            f"success {best['success']:.2f}"
        )
        print("  us per env step: " + ", ".join(f"{k} {v:.1f}" for k, v in
                                                  r["us_per_step"].items()))  # fmt: skip
    if args.sb3_steps > 0:
        # Alternate the two so that a change of machine load hits both alike.
        model = make_sb3(args, args.threads[0])
        ours, theirs = [], []
        for _ in range(args.repeat):
            r = run_fpro(args, args.minibatch[0], args.threads[0], args.sb3_steps)
            ours.append(r["loop_steps_per_s"])
            theirs.append(sb3_rate(model, args.sb3_steps))
        a, b = statistics.median(ours), statistics.median(theirs)
        print(
            f"same env, same settings (B={args.num_envs}, minibatch={args.minibatch[0]}, "
            f"threads={args.threads[0]}), median of {args.repeat} alternating runs of "
            f"{args.sb3_steps:,} steps: fpro PPO {a:,.0f} env-steps/s, SB3 PPO {b:,.0f} "
            f"env-steps/s, fpro/SB3 = {a / b:.2f}x"
        )
    print(f"load average at end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
