"""Cost of one PPO minibatch step (``fpro.agents.ppo``): loss, backward, gradient clipping
and Adam on the default networks, one torch thread; the parts timed separately.

    .venv/bin/python benchmarks/bench_ppo_update.py --minibatch 1024
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import shlex
import statistics
import sys
import time
from collections.abc import Callable


def per_call_ms(fn: Callable[[], object], calls: int, repeats: int = 5) -> float:
    """Median over ``repeats`` of the mean wall time of ``calls`` calls, ms."""
    times = []
    for _ in range(repeats):
        tick = time.perf_counter()
        for _ in range(calls):
            fn()
        times.append((time.perf_counter() - tick) / calls)
    return 1e3 * statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minibatch", type=int, default=1024)
    parser.add_argument("--obs-dim", type=int, default=43, help="aeroengine Pipe-1: 43")
    parser.add_argument("--calls", type=int, default=50)
    args = parser.parse_args()

    import torch

    from fpro.agents import PPOConfig
    from fpro.agents.policy import ActorCritic
    from fpro.agents.ppo import Batch, clip_gradients, ppo_loss

    torch.set_num_threads(1)
    config = PPOConfig()
    model = ActorCritic(args.obs_dim, 4, config.hidden_sizes, config.init_log_std)
    optimizer = torch.optim.Adam(model.parameters(), lr=config.learning_rate, eps=1e-5)
    n = args.minibatch
    columns = {f.name: torch.randn(n) for f in dataclasses.fields(Batch)}
    columns.update(obs=torch.randn(n, args.obs_dim), actions=torch.randn(n, 4),
                   noise=torch.zeros(n, 4))  # fmt: skip
    batch = Batch(**columns)

    def loss():
        return ppo_loss(model, batch, config.clip_coef, config.vf_coef, config.ent_coef,
                        config.clip_vloss, config.norm_adv)  # fmt: skip

    def backward():
        optimizer.zero_grad(set_to_none=True)
        loss().loss.backward()

    def step():
        backward()
        clip_gradients(model, config.max_grad_norm)
        optimizer.step()

    for _ in range(20):
        step()  # warm-up
    print("command:", shlex.join([sys.executable, *sys.argv]))
    print(f"cores: {os.cpu_count()}  (load average {os.getloadavg()[0]:.2f} at start); "
          f"hidden {config.hidden_sizes}, minibatch {n}, obs {args.obs_dim}, one torch thread")
    whole = per_call_ms(step, args.calls)
    print(f"minibatch step {whole:.2f} ms: loss {per_call_ms(loss, args.calls):.2f}, "
          f"loss + backward {per_call_ms(backward, args.calls):.2f}, clip "
          f"{per_call_ms(lambda: clip_gradients(model, 0.5), args.calls):.2f}, Adam "
          f"{per_call_ms(optimizer.step, args.calls):.2f} ms")
    per_sample = whole / n * config.update_epochs * 1e3
    print(f"{config.update_epochs} epochs: {per_sample:.1f} us per collected sample "
          f"(25,000 steps/s leaves 40 us per step)")


if __name__ == "__main__":
    main()
