"""The hand-written gradient of the clipped PPO loss against autograd on the same loss."""

from __future__ import annotations

import pytest
import torch

from fpro.agents.policy import ActorCritic, gaussian_log_prob
from fpro.agents.ppo import Batch, proximal
from fpro.agents.ppo_grad import layer_chain, loss_and_grads, model_chains, reference_loss
from fpro.methods.ppg import PPGActorCritic

OBS = 11


def _batch(model, n: int, seed: int) -> Batch:
    gen = torch.Generator().manual_seed(seed)
    obs = torch.randn(n, OBS, generator=gen)
    with torch.no_grad():
        noise = (2 * torch.rand(n, 4, generator=gen) - 1) * 0.05
        actions = model.mean(obs) + noise + 0.4 * torch.randn(n, 4, generator=gen)
        # old log-probabilities off by up to +-0.4: some ratios leave the clip range
        logp = gaussian_log_prob(actions, model.mean(obs) + noise, model.log_std)
        logp = logp + 0.4 * (2 * torch.rand(n, generator=gen) - 1)
        values = model.value(obs) + 0.3 * torch.randn(n, generator=gen)
    return Batch(obs, actions, noise, logp, values, torch.randn(n, generator=gen),
                 values + torch.randn(n, generator=gen))  # fmt: skip


@pytest.mark.parametrize("make", [ActorCritic, PPGActorCritic])
@pytest.mark.parametrize(("clip_vloss", "norm_adv", "ent_coef", "decoupled"),
                         [(False, True, 0.0, False), (True, False, 0.01, False),
                          (True, True, 0.0, False), (False, True, 0.0, True)])  # fmt: skip
def test_gradient_and_loss_match_autograd(make, clip_vloss, norm_adv, ent_coef, decoupled):
    torch.manual_seed(0)
    model = make(OBS, 4, (32, 24), -0.7)
    batch = _batch(model, 256, seed=1)
    if decoupled:  # the ratio to the current policy, weighted by pi_prox / pi_behaviour
        batch = proximal(model, batch)
        assert float(batch.weights.std()) > 0.1
        shift = 2 * torch.rand(256, generator=torch.Generator().manual_seed(2)) - 1
        batch.log_probs += 0.4 * shift  # some ratios outside the clip range again
    args = (0.15, 0.5, ent_coef, clip_vloss, norm_adv)
    model.zero_grad(set_to_none=True)
    reference = reference_loss(model, batch, *args)
    reference.backward()
    expected = {name: p.grad.clone() for name, p in model.named_parameters()
                if p.grad is not None}  # fmt: skip
    model.zero_grad(set_to_none=True)
    terms = loss_and_grads(model, *model_chains(model), batch, *args)
    assert float(terms.loss) == pytest.approx(float(reference.detach()), rel=1e-5, abs=1e-6)
    got = {name: p.grad for name, p in model.named_parameters() if p.grad is not None}
    assert got.keys() == expected.keys()  # PPG's aux head gets no gradient here either
    clipped = (terms.clip_frac > 0) & (terms.clip_frac < 1)
    assert clipped  # the case exercises both branches of the clipped surrogate
    for name, grad in expected.items():
        torch.testing.assert_close(got[name], grad, rtol=1e-4, atol=1e-6, msg=name)


def test_chains_refuse_layers_without_a_hand_written_gradient():
    with pytest.raises(TypeError, match="ReLU"):
        layer_chain([torch.nn.Sequential(torch.nn.Linear(3, 3), torch.nn.ReLU())])
    model = ActorCritic(OBS, 4)
    model.critic = torch.nn.Sequential(torch.nn.Linear(OBS, 8), torch.nn.Linear(8, 1))
    with pytest.raises(ValueError, match="Linear"):
        model_chains(model)
