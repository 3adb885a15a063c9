"""Cost of one PPO minibatch step on the default networks: the hand-written gradient
(``fpro.agents.ppo_grad``) with fused Adam, as training runs it, against the same loss
through autograd with per-tensor Adam, for each torch thread count; parts timed separately.

    .venv/bin/python benchmarks/bench_ppo_update.py --minibatch 1024 --threads 1 2

A thread count above 1 pays only without ``OMP_WAIT_POLICY=PASSIVE`` (docs/training.md,
"Threads"); this script leaves the variable as it finds it and prints it.
``--matmul-precision fp32 bf16`` also times the step with oneDNN's bf16 matrix products
for float32 tensors (``torch.backends.mkldnn.matmul.fp32_precision``; fast on CPUs with
AMX), not a training setting: it prints how far its gradient is from float32's.
"""

from __future__ import annotations

import argparse
import os
import shlex
import statistics
import sys
import time
from collections.abc import Callable
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import torch


def per_call_ms(fn: Callable[[], object], calls: int, repeats: int = 5) -> float:
    """Median over ``repeats`` of the mean wall time of ``calls`` calls, ms."""
    for _ in range(10):
        fn()  # warm-up
    times = []
    for _ in range(repeats):
        tick = time.perf_counter()
        for _ in range(calls):
            fn()
        times.append((time.perf_counter() - tick) / calls)
    return 1e3 * statistics.median(times)


def set_matmul_precision(precision: str) -> bool:
    """Use ``precision`` ("fp32" or "bf16") for float32 matrix products; False where this
    torch has no such switch."""
    import torch

    matmul = getattr(getattr(torch.backends, "mkldnn", None), "matmul", None)
    if matmul is None or not hasattr(matmul, "fp32_precision"):
        return precision == "fp32"
    matmul.fp32_precision = "bf16" if precision == "bf16" else "ieee"
    return True


def gradient_vector(model: torch.nn.Module) -> torch.Tensor:
    """The model's gradients, flattened into one tensor."""
    import torch

    return torch.cat([p.grad.reshape(-1) for p in model.parameters() if p.grad is not None])


def measure(n: int, threads: list[int], obs_dim: int, calls: int,
            precisions: list[str]) -> None:  # fmt: skip
    """Print the step and its parts for minibatch size ``n`` at each thread count."""
    import torch

    from fpro.agents import PPOConfig
    from fpro.agents.policy import ActorCritic, gaussian_log_prob
    from fpro.agents.ppo import Batch, clip_gradients, make_optimizer
    from fpro.agents.ppo_grad import loss_and_grads, model_chains, reference_loss

    config = PPOConfig()
    torch.manual_seed(0)
    model = ActorCritic(obs_dim, 4, config.hidden_sizes, config.init_log_std)
    obs = torch.randn(n, obs_dim)
    with torch.no_grad():
        actions = model.mean(obs) + 0.37 * torch.randn(n, 4)
        logp = gaussian_log_prob(actions, model.mean(obs), model.log_std)
    batch = Batch(obs, actions, torch.zeros(n, 4), logp + 0.1 * torch.randn(n),
                  torch.randn(n), torch.randn(n), torch.randn(n))  # fmt: skip
    loss_args = (config.clip_coef, config.vf_coef, config.ent_coef, config.clip_vloss,
                 config.norm_adv)  # fmt: skip
    chains = model_chains(model)
    fused = make_optimizer(model, 0.0)
    looped = torch.optim.Adam(model.parameters(), lr=0.0, eps=1e-5)

    def grads() -> None:
        loss_and_grads(model, *chains, batch, *loss_args)

    def autograd() -> None:
        model.zero_grad(set_to_none=True)
        reference_loss(model, batch, *loss_args).backward()

    def clip() -> None:
        clip_gradients(model, config.max_grad_norm)

    def step() -> None:
        grads()
        clip()
        fused.step()

    def autograd_step() -> None:
        autograd()
        clip()
        looped.step()

    parts = {"step": step, "autograd step": autograd_step, "gradient": grads,
             "autograd gradient": autograd, "fused Adam": fused.step,
             "per-tensor Adam": looped.step, "clip": clip}  # fmt: skip
    set_matmul_precision("fp32")
    grads()
    reference = gradient_vector(model).clone()
    for count, precision in ((c, p) for c in threads for p in precisions):
        torch.set_num_threads(count)
        if not set_matmul_precision(precision):
            print(f"{precision}: this torch has no oneDNN matmul precision switch")
            continue
        grads()
        error = float((gradient_vector(model) - reference).norm() / reference.norm())
        ms = {name: per_call_ms(fn, calls) for name, fn in parts.items()}
        per_sample = ms["step"] / n * config.update_epochs * 1e3
        print(f"minibatch {n}, {count} thread(s), {precision} matmul (gradient off float32's "
              f"by {error:.1e} relative): step {ms['step']:.2f} ms, autograd step "
              f"{ms['autograd step']:.2f} ({ms['autograd step'] / ms['step']:.2f}x); gradient "
              f"{ms['gradient']:.2f} (autograd {ms['autograd gradient']:.2f}), Adam fused "
              f"{ms['fused Adam']:.2f} (per-tensor {ms['per-tensor Adam']:.2f}), clip "
              f"{ms['clip']:.2f} ms; {config.update_epochs} epochs: {per_sample:.1f} us per "
              "collected sample")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minibatch", type=int, nargs="+", default=[1024])
    parser.add_argument("--threads", type=int, nargs="+", default=[1])
    parser.add_argument("--obs-dim", type=int, default=43, help="aeroengine Pipe-1: 43")
    parser.add_argument("--calls", type=int, default=40)
    parser.add_argument("--matmul-precision", nargs="+", default=["fp32"],
                        choices=["fp32", "bf16"])
    args = parser.parse_args()
    import fpro  # noqa: F401  (sets OMP_WAIT_POLICY as any fpro run does)

    print("command:", shlex.join([sys.executable, *sys.argv]))
    print(f"cores: {os.cpu_count()} (load average {os.getloadavg()[0]:.2f} at start); "
          f"OMP_WAIT_POLICY={os.environ.get('OMP_WAIT_POLICY', '(unset)')}, "
          f"GOMP_SPINCOUNT={os.environ.get('GOMP_SPINCOUNT', '(unset)')}")  # fmt: skip
    for n in args.minibatch:
        measure(n, args.threads, args.obs_dim, args.calls, args.matmul_precision)


if __name__ == "__main__":
    main()
