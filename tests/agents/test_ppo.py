"""Noise injection (Section 3.3.2), GAE and the clipped PPO loss on hand-made cases."""

from __future__ import annotations

import math

import pytest
import torch
from torch.distributions import Normal

from fpro.agents.policy import ActorCritic, gaussian_entropy, gaussian_log_prob
from fpro.agents.ppo import Batch, compute_gae, draw_actions
from fpro.agents.ppo_grad import loss_and_grads, model_chains


def _draw(noise_injection: bool, alpha: float = 0.01, rows: int = 4096):
    gen = torch.Generator().manual_seed(3)
    mean = torch.linspace(-0.8, 0.8, rows * 4).reshape(rows, 4)
    log_std = torch.tensor([-0.5, -1.0, -2.0, -3.0])
    draws = draw_actions(mean.shape, log_std, alpha, noise_injection, gen)
    return mean, log_std, draws, mean + draws.offset


def test_noise_injection_log_prob_uses_the_perturbed_mean():
    mean, log_std, draw, actions = _draw(True)
    assert torch.all(draw.noise.abs() <= 0.01)
    assert draw.noise.abs().max() > 0.009  # uniform over the whole interval
    assert abs(float(draw.noise.mean())) < 1e-3
    by_hand = Normal(mean + draw.noise, log_std.exp()).log_prob(actions).sum(-1)
    torch.testing.assert_close(draw.log_prob, by_hand)
    unperturbed = Normal(mean, log_std.exp()).log_prob(actions).sum(-1)
    # sigma = e^-3 on the last axis makes z of 0.01 matter: the two densities differ.
    assert (draw.log_prob - unperturbed).abs().mean() > 1e-2
    # the actions are centred on mu + z, not on mu
    resid = (actions - mean - draw.noise) / log_std.exp()
    assert abs(float(resid.mean())) < 0.05 and abs(float(resid.std()) - 1.0) < 0.05


def test_without_noise_injection_z_is_zero():
    mean, log_std, draw, actions = _draw(False)
    assert torch.count_nonzero(draw.noise) == 0
    by_hand = Normal(mean, log_std.exp()).log_prob(actions).sum(-1)
    torch.testing.assert_close(draw.log_prob, by_hand)


def test_entropy_matches_torch_normal():
    log_std = torch.tensor([-0.5, 0.0, 0.3, -2.0])
    expected = Normal(torch.zeros(4), log_std.exp()).entropy().sum()
    torch.testing.assert_close(gaussian_entropy(log_std), expected)
    torch.testing.assert_close(
        gaussian_log_prob(torch.ones(2, 4), torch.zeros(2, 4), log_std),
        Normal(torch.zeros(4), log_std.exp()).log_prob(torch.ones(2, 4)).sum(-1),
    )


def test_gae_hand_computed_with_an_episode_end():
    gamma, lam = 0.9, 0.8
    rewards = torch.tensor([[1.0], [2.0], [3.0]])
    values = torch.tensor([[0.5], [1.0], [1.5]])
    dones = torch.tensor([[0.0], [1.0], [0.0]])
    next_value = torch.tensor([2.0])
    adv, ret = compute_gae(rewards, values, dones, next_value, gamma, lam)
    d2 = 3.0 + 0.9 * 2.0 - 1.5  # continues into next_value
    d1 = 2.0 - 1.0  # episode ends at t = 1: no bootstrap, no trace across
    d0 = 1.0 + 0.9 * 1.0 - 0.5
    a2, a1 = d2, d1
    a0 = d0 + gamma * lam * a1
    torch.testing.assert_close(adv[:, 0], torch.tensor([a0, a1, a2]))
    torch.testing.assert_close(ret, adv + values)


def ppo_loss(model, batch, clip_coef, vf_coef, ent_coef, clip_vloss, norm_adv):
    return loss_and_grads(model, *model_chains(model), batch, clip_coef, vf_coef, ent_coef,
                          clip_vloss, norm_adv)  # fmt: skip


def _constant_model(mean: float, value: float, log_std: float = 0.0) -> ActorCritic:
    model = ActorCritic(obs_dim=3, act_dim=4, init_log_std=log_std)
    with torch.no_grad():
        model.actor_mean[-1].weight.zero_()
        model.actor_mean[-1].bias.fill_(mean)
        model.critic[-1].weight.zero_()
        model.critic[-1].bias.fill_(value)
    return model


def _batch(model: ActorCritic, log_ratio: torch.Tensor, adv: torch.Tensor, noise=None) -> Batch:
    n = adv.shape[0]
    actions = torch.full((n, 4), 0.3)
    noise = torch.zeros(n, 4) if noise is None else noise
    with torch.no_grad():
        mean = model.mean(torch.zeros(n, 3)) + noise
        logp = gaussian_log_prob(actions, mean, model.log_std)
    return Batch(
        obs=torch.zeros(n, 3), actions=actions, noise=noise, log_probs=logp - log_ratio,
        values=torch.zeros(n), advantages=adv, returns=torch.ones(n),
    )  # fmt: skip


def test_clipped_surrogate_and_value_loss_hand_case():
    model = _constant_model(mean=0.1, value=0.5)
    ratios = torch.tensor([1.5, 0.5, 0.5, 1.5])
    adv = torch.tensor([1.0, -1.0, 1.0, -1.0])
    batch = _batch(model, ratios.log(), adv)
    terms = ppo_loss(model, batch, clip_coef=0.15, vf_coef=0.5, ent_coef=0.01,
                     clip_vloss=True, norm_adv=False)  # fmt: skip
    # max(-A r, -A clip(r, 0.85, 1.15)) per sample
    expected_pg = (-1.15 + 0.85 - 0.5 + 1.5) / 4
    assert float(terms.policy_loss) == pytest.approx(expected_pg, abs=1e-6)
    # V_new = 0.5, V_old = 0, return 1: clipped V = 0.15 -> 0.5 * max(0.25, 0.7225)
    assert float(terms.value_loss) == pytest.approx(0.5 * 0.7225, abs=1e-6)
    entropy = 4 * (0.5 + 0.5 * math.log(2 * math.pi))
    assert float(terms.entropy) == pytest.approx(entropy, abs=1e-5)
    assert terms.loss.item() == pytest.approx(
        expected_pg + 0.5 * 0.5 * 0.7225 - 0.01 * entropy, abs=1e-5
    )
    assert float(terms.clip_frac) == 1.0
    unclipped = ppo_loss(model, batch, 0.15, 0.5, 0.0, clip_vloss=False, norm_adv=False)
    assert float(unclipped.value_loss) == pytest.approx(0.5 * 0.25, abs=1e-6)


def test_loss_ratio_is_evaluated_under_mu_plus_stored_noise():
    model = _constant_model(mean=0.0, value=0.0, log_std=-3.0)
    noise = torch.full((8, 4), 0.01)
    adv = torch.linspace(-1, 1, 8)
    batch = _batch(model, torch.zeros(8), adv, noise=noise)  # behaviour = N(mu + z, sigma)
    same = ppo_loss(model, batch, 0.15, 0.5, 0.0, True, norm_adv=False)
    assert float(same.approx_kl) == pytest.approx(0.0, abs=1e-7)
    assert float(same.clip_frac) == 0.0
    assert float(same.policy_loss) == pytest.approx(-float(adv.mean()), abs=1e-6)
    # Dropping z changes the density of the same actions: the ratio leaves 1.
    no_z = Batch(**{**batch.__dict__, "noise": torch.zeros(8, 4)})
    other = ppo_loss(model, no_z, 0.15, 0.5, 0.0, True, norm_adv=False)
    assert float(other.approx_kl) > 1e-3


def test_per_step_discounts_match_a_constant_and_compose_over_durations():
    torch.manual_seed(0)
    rewards, values = torch.randn(6, 3), torch.randn(6, 3)
    dones = torch.zeros(6, 3)
    dones[2, 1] = 1.0
    next_value = torch.randn(3)
    constant = compute_gae(rewards, values, dones, next_value, 0.9, 0.95)
    tensor = compute_gae(rewards, values, dones, next_value, torch.full((6, 3), 0.9), 0.95)
    for a, b in zip(constant, tensor, strict=True):
        torch.testing.assert_close(a, b)
    # lambda = 1, one reward at the end: two half-duration steps discount it like one step
    zero_v = torch.zeros(2, 1)
    half = torch.full((2, 1), 0.9**0.5)
    _, ret = compute_gae(torch.tensor([[0.0], [1.0]]), zero_v, torch.zeros(2, 1),
                         torch.zeros(1), half, 1.0)  # fmt: skip
    assert ret[0, 0].item() == pytest.approx(0.9**0.5)
