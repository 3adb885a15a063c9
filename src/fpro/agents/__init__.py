"""FPRO-PPO: the noise-injected PPO agent of Section 3.3.2 and its training loop.

Public API::

    from fpro.agents import PPOConfig, train, load_policy, rollout_deterministic
    result = train("simple", "S-1", PPOConfig.for_algo("fpro", total_steps=200_000), "out/run")
    policy = load_policy(result.policy_file)
    episodes = rollout_deterministic(policy, "simple", "S-1")

Importing this package sets ``OMP_WAIT_POLICY=PASSIVE`` unless the variable is set: the
OpenMP worker threads of numba's field kernels and of torch otherwise busy-wait after each
parallel region and, on 2 shared cores, starve the other runtime (measured on the simple
scene under load: one rollout + update 2-10x slower). It takes effect only when set before
torch and numba's OpenMP layer load, so import ``fpro.agents`` before ``torch``.
"""

import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from fpro.agents.api import rollout_deterministic, train
from fpro.agents.config import PPOConfig
from fpro.agents.policy import Policy, load_policy
from fpro.agents.trainer import TrainResult

__all__ = ["PPOConfig", "Policy", "TrainResult", "load_policy", "rollout_deterministic", "train"]
