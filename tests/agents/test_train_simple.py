"""FPRO-PPO on the real environment: a short run on the ``simple`` scene improves the policy."""

from __future__ import annotations

import math

import pytest
import torch

from fpro.agents import PPOConfig, load_policy, rollout_deterministic, train
from fpro.agents.policy import ActorCritic
from fpro.agents.rollout import evaluate
from fpro.env.core import BatchedRoutingCore

pytestmark = pytest.mark.slow


def test_short_training_on_simple_improves_the_deterministic_policy(tmp_path):
    config = PPOConfig(total_steps=4 * 32 * 64, num_envs=32, minibatch_size=512,
                       update_epochs=5, torch_threads=1, seed=0)  # fmt: skip
    # the untrained policy, initialised as the trainer initialises it
    torch.manual_seed(config.seed)
    core = BatchedRoutingCore("simple", "S-1", 1)
    before = evaluate(core, ActorCritic(core.obs_dim, 4, init_log_std=config.init_log_std), 0)

    result = train("simple", "S-1", config, tmp_path, progress=False)
    best = result.best
    assert best["return"] > before["return"] + 2.0
    assert best["l_align"] < before["l_align"] - 1.0

    # the kept policy routes the same episode again, recorded as a PipePath with metrics
    policy = load_policy(result.policy_file)
    assert policy.identity["scene"] == "simple" and policy.identity["task"] == "S-1"
    (episode,) = rollout_deterministic(policy, "simple")
    assert episode.metrics["return"] == pytest.approx(best["return"], rel=1e-6)
    assert episode.metrics["l_align"] == pytest.approx(best["l_align"], rel=1e-6)
    assert episode.metrics["steps"] == best["length"]
    pl = episode.path.length + episode.lead_out_mm
    assert math.isclose(pl, best["pl_mm"], rel_tol=1e-6)


def test_a_long_pipe_is_told_it_may_need_more_steps(tmp_path, monkeypatch):
    import fpro.agents.api as api
    from fpro.env.config import EnvConfig

    env = EnvConfig()
    env = env.model_copy(update={"reward": env.reward.model_copy(update={"guide": "none"})})
    config = PPOConfig(total_steps=1, num_envs=2, minibatch_size=64, torch_threads=1)
    told: dict[int, list[str]] = {}
    for horizon in (api.LONG_HORIZON_STEPS, api.LONG_HORIZON_STEPS + 20):
        monkeypatch.setattr(api, "task_horizon", lambda *args, h=horizon: h)
        told[horizon] = []
        train("simple", "S-1", config, tmp_path / str(horizon), env_config=env, progress=False,
              notify=told[horizon].append)  # fmt: skip
    assert not any("a long pipe" in m for m in told[api.LONG_HORIZON_STEPS])
    long = api.LONG_HORIZON_STEPS + 20
    assert any(f"a long pipe (horizon {long} steps): 1 update in" in m for m in told[long])
