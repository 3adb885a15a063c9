"""The learner's fixes: separate gradient clipping, the return scale, run files and --set."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from fpro.agents.config import PPOConfig
from fpro.agents.policy import ActorCritic
from fpro.agents.ppo import actor_parameters, clip_gradients
from fpro.agents.returns import ReturnScaler
from fpro.agents.rollout import rank
from fpro.agents.run_config import load_run_config
from fpro.errors import InputError


def _grad_norm(params) -> float:
    return float(torch.linalg.vector_norm(torch.stack([p.grad.norm() for p in params])))


def test_actor_step_is_not_scaled_by_the_critic_gradient():
    torch.manual_seed(0)
    model = ActorCritic(8, 4)
    obs = torch.randn(64, 8)
    # a small actor loss and a huge critic loss, as raw returns of tens of units give
    loss = (model.mean(obs).sum() + model.log_std.sum()) * 1e-3
    loss = loss + 1e4 * model.value(obs).square().mean()
    loss.backward()
    actor_before = _grad_norm(actor_parameters(model))
    assert actor_before < 0.5  # below the clip: must stay as it is
    actor, critic = clip_gradients(model, 0.5)
    assert critic > 100 * actor
    assert _grad_norm(actor_parameters(model)) == pytest.approx(actor_before, rel=1e-6)
    assert _grad_norm(list(model.critic.parameters())) == pytest.approx(0.5, rel=1e-4)
    # one joint clip (the old behaviour) would have scaled the actor by 0.5 / critic
    joint = 0.5 / np.hypot(actor, critic)
    assert joint * actor_before < 0.01 * actor_before


def test_return_scaler_brings_the_discounted_return_to_unit_spread():
    rng = np.random.default_rng(0)
    scaler = ReturnScaler()
    gamma = 0.95
    for _ in range(20):
        rewards = rng.normal(3.0, 20.0, (64, 32)).astype(np.float32)
        dones = (rng.uniform(size=(64, 32)) < 0.05).astype(np.float32)
        scaled = scaler.scale_rollout(rewards, dones, gamma)
    np.testing.assert_allclose(scaled, rewards * scaler.scale, rtol=1e-6)
    returns = np.zeros(32)
    seen = []
    for t in range(64):
        returns = returns * gamma + scaled[t]
        seen.append(returns.copy())
        returns *= 1 - dones[t]
    assert 0.6 < np.std(seen) < 1.4
    copy = ReturnScaler()
    copy.load_state_dict(scaler.state_dict())
    assert copy.scale == scaler.scale


def test_rank_prefers_an_aligned_end_over_one_crossing_the_port():
    crossing = {"success": 0.0, "l_align": 0.04, "end_error_mm": 2.0 + 100 * 0.6, "pl_mm": 400}
    aligned = {"success": 0.0, "l_align": 0.09, "end_error_mm": 3.6 + 100 * 0.02, "pl_mm": 450}
    assert rank(aligned) < rank(crossing)
    assert rank({**crossing, "success": 1.0}) < rank(aligned)


def test_rollout_defaults_to_the_task_horizon():
    config = PPOConfig()
    assert config.rollout_steps is None
    assert config.with_horizon(120).batch_size == config.num_envs * 120
    with pytest.raises(ValueError, match="rollout_steps"):
        _ = config.batch_size


def test_run_file_and_overrides(tmp_path):
    run = tmp_path / "run.yaml"
    run.write_text("ppo:\n  noise_alpha: 0.05\n  total_steps: 1000\nenv:\n  reward:\n"
                   "    preset: paper\n", encoding="utf-8")  # fmt: skip
    ppo, env = load_run_config(run, ["seed=3", "env.goal_frame=local", "w_len=0.02"])
    assert (ppo.noise_alpha, ppo.total_steps, ppo.seed) == (0.05, 1000, 3)
    assert env.reward.preset == "paper" and env.goal_frame == "local"
    assert env.reward.w_len == 0.02 and env.reward.r_fail == 0.0  # paper's default kept


@pytest.mark.parametrize(
    ("text", "sets", "match"),
    [
        ("ppo:\n  noise_alfa: 0.1\n", [], "ppo.noise_alfa"),
        ("learner: {}\n", [], "unknown section"),
        ("ppo: [1, 2\n", [], "not valid YAML at line"),
        ("", ["nosuch=1"], "no such setting"),
        ("", ["noise_alpha"], "KEY=VALUE"),
        ("", ["noise_alpha=-1"], "ppo.noise_alpha"),
    ],
)
def test_bad_run_settings_name_the_field(tmp_path, text, sets, match):
    run = tmp_path / "run.yaml"
    run.write_text(text, encoding="utf-8")
    with pytest.raises(InputError, match=match):
        load_run_config(run, sets)
