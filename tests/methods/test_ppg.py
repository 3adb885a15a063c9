"""PPG: the auxiliary phase on a fixed buffer, and a short run on ``simple``."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
import torch

from fpro.agents import PPOConfig
from fpro.agents.policy import ActorCritic
from fpro.agents.ppo import Batch
from fpro.agents.ppo_grad import loss_and_grads, model_chains
from fpro.methods.ppg import POLICY_FILE, PPGActorCritic, PPGConfig, PPGMethod, auxiliary_phase
from fpro.scene import load_scene

OBS_DIM = 12


def _buffer(n: int = 2048) -> tuple[torch.Tensor, torch.Tensor]:
    gen = torch.Generator().manual_seed(0)
    obs = torch.randn(n, OBS_DIM, generator=gen)
    return obs, 3.0 * torch.sin(obs[:, 0]) + obs[:, 1]


def _phase(beta_clone: float, epochs: int = 4):
    """One auxiliary phase from a fixed initialisation; returns (stats, mean actions
    before, after). The mean head gets gain 1 so that trunk changes show in mu."""
    obs, returns = _buffer()
    torch.manual_seed(1)
    model = PPGActorCritic(OBS_DIM, 4, (64, 64))
    torch.nn.init.orthogonal_(model.mean_head[0].weight, 1.0)
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-3, eps=1e-5)
    config = PPGConfig(ppo=PPOConfig(num_envs=32, minibatch_size=256), e_auxiliary=epochs,
                       beta_clone=beta_clone, aux_minibatch_size=256)  # fmt: skip
    with torch.no_grad():
        before = model.mean(obs).clone()
    stats = auxiliary_phase(model, optimizer, obs, returns, config, torch.Generator())
    with torch.no_grad():
        after = model.mean(obs)
    return stats, before, after


def test_kl_is_zero_at_the_start_and_the_aux_value_loss_decreases():
    stats, _, _ = _phase(beta_clone=1.0)
    assert stats.kl[0] == pytest.approx(0.0, abs=1e-9)  # pi_old is the policy at the start
    assert max(stats.kl) > 1e-6  # ... and then the policy moves
    assert len(stats.aux_value_loss) == 4
    assert stats.aux_value_loss[-1] < 0.5 * stats.aux_value_loss[0]
    assert stats.value_loss[-1] < 0.5 * stats.value_loss[0]  # the value net's extra epochs


def test_a_large_beta_clone_keeps_the_policy_mean():
    _, before0, after0 = _phase(beta_clone=0.0)
    _, before1, after1 = _phase(beta_clone=1000.0)
    torch.testing.assert_close(before0, before1)  # same start
    free = float((after0 - before0).abs().mean())
    cloned = float((after1 - before1).abs().mean())
    print(f"mean |d mu|: beta 0 -> {free:.4f}, beta 1000 -> {cloned:.4f}")
    assert cloned < 0.01
    assert free > 0.05  # without the clone term the distillation drags mu along


def test_ppg_model_has_the_actor_critic_interface_of_fpro_ppo():
    torch.manual_seed(0)
    ppg, ppo = PPGActorCritic(OBS_DIM, 4), ActorCritic(OBS_DIM, 4)
    obs = torch.randn(16, OBS_DIM)
    for model in (ppg, ppo):
        assert model.mean(obs).shape == (16, 4) and model.value(obs).shape == (16,)
    batch = Batch(obs, torch.randn(16, 4), torch.zeros(16, 4), torch.zeros(16), torch.zeros(16),
                  torch.randn(16), torch.randn(16))  # fmt: skip
    loss_and_grads(ppg, *model_chains(ppg), batch, 0.15, 0.5, 0.0, True, True)
    assert ppg.aux_head[0].weight.grad is None  # the policy phase does not train the aux head
    assert ppg.mean_head[0].weight.grad is not None and ppg.critic[0].weight.grad is not None


@pytest.mark.slow
def test_short_ppg_run_on_simple_improves_on_a_random_policy(tmp_path, random_return):
    ppo = PPOConfig(noise_injection=False, num_envs=32, rollout_steps=64, minibatch_size=512)
    config = PPGConfig(ppo=ppo, n_iteration=4, e_auxiliary=3, aux_minibatch_size=1024)
    result = PPGMethod(config)(load_scene("simple"), "S-1", 0, 32 * 32 * 64, tmp_path)
    with open(result.progress_csv, newline="") as handle:
        rows = [{k: float(v) if v else math.nan for k, v in r.items()}
                for r in csv.DictReader(handle)]  # fmt: skip
    baseline = random_return("S-1")
    late = np.mean([r["mean_return"] for r in rows[-4:]])
    print(f"ppg: random {baseline:.2f}, late training return {late:.2f}")
    assert late > baseline + 2.0
    assert len(rows) == 32 and result.steps == 32 * 32 * 64
    # an auxiliary phase after every 4th iteration (the log repeats the last phase's losses)
    phases = {r["aux_value_loss"] for r in rows if not math.isnan(r["aux_value_loss"])}
    assert math.isnan(rows[2]["aux_kl"]) and not math.isnan(rows[3]["aux_kl"])
    assert len(phases) == 8
    # two integrations of the same nodes (the env: 20 substeps a segment; the path: 1 mm)
    assert result.metrics["l_align"] == pytest.approx(rows[-1]["best_l_align"], rel=1e-4)
    assert (tmp_path / POLICY_FILE).is_file() and result.refined is not None
