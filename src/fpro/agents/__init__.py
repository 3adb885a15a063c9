"""FPRO-PPO: the noise-injected PPO agent of Section 3.3.2 and its training loop.

Public API::

    from fpro.agents import PPOConfig, train, load_policy, rollout_deterministic
    result = train("simple", "S-1", PPOConfig.for_algo("fpro", total_steps=200_000), "out/run")
    policy = load_policy(result.policy_file)
    episodes = rollout_deterministic(policy, "simple", "S-1")

``import fpro`` (done by any ``fpro.*`` import) sets ``OMP_WAIT_POLICY=PASSIVE``; see
:mod:`fpro`.
"""

from fpro.agents.api import rollout_deterministic, train
from fpro.agents.config import PPOConfig
from fpro.agents.policy import Policy, load_policy
from fpro.agents.trainer import TrainResult

__all__ = ["PPOConfig", "Policy", "TrainResult", "load_policy", "rollout_deterministic", "train"]
