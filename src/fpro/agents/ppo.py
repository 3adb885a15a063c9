"""The pieces of FPRO-PPO: noise-injected sampling, GAE(lambda) and the update (its loss
and gradient are in ``fpro.agents.ppo_grad``).

Shapes: T = rollout steps, B = batch rows (environments), A = action size (4), O = obs size.

Noise injection (Section 3.3.2): at rollout a vector z ~ U(-alpha, alpha)^A is added to the
policy mean, the action is sampled from N(mu + z, sigma^2), and z is stored with the
transition; the policy loss evaluates the log-probability of the stored action under
N(mu_new(o) + z, sigma_new^2), so the ratio compares the same perturbed distribution.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from fpro.agents.config import PPOConfig
from fpro.agents.policy import ActorCritic, gaussian_log_prob, standard_log_prob
from fpro.agents.ppo_grad import loss_and_grads, model_chains


@dataclass
class ActionDraws:
    """Pre-drawn randomness of the noise-injected Gaussian policy for any mean mu: the
    action is ``mu + offset``; ``log_prob`` is its log-density under N(mu + z, sigma^2),
    which does not depend on mu, so a whole rollout is drawn at once."""

    noise: torch.Tensor  # (..., A) z, zeros without noise injection
    offset: torch.Tensor  # (..., A) z + sigma * eps
    log_prob: torch.Tensor  # (...,) log N(mu + offset; mu + z, sigma^2)


def draw_actions(
    shape: tuple[int, ...],
    log_std: torch.Tensor,
    alpha: float,
    noise_injection: bool,
    generator: torch.Generator,
) -> ActionDraws:
    """Draw z ~ U(-alpha, alpha)^A (or 0) and eps ~ N(0, 1)^A for ``shape`` (..., A), so that
    mu + z + sigma eps ~ N(mu + z, sigma^2) (Eq. 24, Section 3.3.2)."""
    if noise_injection and alpha > 0:
        noise = (2.0 * torch.rand(shape, generator=generator) - 1.0) * alpha
    else:
        noise = torch.zeros(shape)
    eps = torch.randn(shape, generator=generator)
    return ActionDraws(noise, noise + torch.exp(log_std) * eps,
                       standard_log_prob(eps.square(), log_std))  # fmt: skip


def compute_gae(
    rewards: torch.Tensor,
    values: torch.Tensor,
    dones: torch.Tensor,
    next_value: torch.Tensor,
    gamma: float | torch.Tensor,
    lam: float,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Generalised advantage estimates and returns.

    ``rewards``, ``values``, ``dones`` are (T, B); ``dones[t]`` is 1 where the episode ended
    at step t (its successor observation belongs to a new episode); ``next_value`` (B,) is
    V of the observation after the last step; ``gamma`` a number or the (T, B) discount of
    each step (a semi-Markov step of its own duration). Returns (advantages, returns), both
    (T, B): delta_t = r_t + g_t V_{t+1} (1 - d_t) - V_t,  A_t = delta_t + g_t lam (1 - d_t)
    A_{t+1}.
    """
    steps = rewards.shape[0]
    advantages = torch.zeros_like(rewards)
    last = torch.zeros_like(next_value)
    per_step = isinstance(gamma, torch.Tensor)
    for t in reversed(range(steps)):
        v_next = next_value if t == steps - 1 else values[t + 1]
        keep = 1.0 - dones[t]
        g = gamma[t] if per_step else gamma
        delta = rewards[t] + g * v_next * keep - values[t]
        last = delta + g * lam * keep * last
        advantages[t] = last
    return advantages, advantages + values


@dataclass
class Batch:
    """Flat training samples (N = T*B rows) of one rollout."""

    obs: torch.Tensor  # (N, O) normalised observations the policy saw
    actions: torch.Tensor  # (N, A) unclipped actions
    noise: torch.Tensor  # (N, A) injected z
    log_probs: torch.Tensor  # (N,) behaviour log-probabilities
    values: torch.Tensor  # (N,) V at rollout
    advantages: torch.Tensor  # (N,)
    returns: torch.Tensor  # (N,)
    #: (N,) pi_prox / pi_behaviour of the decoupled objective (:func:`proximal`); None
    #: where the behaviour policy is the proximal one (on-policy rollouts)
    weights: torch.Tensor | None = None

    def __getitem__(self, index: torch.Tensor) -> Batch:
        fields = (getattr(self, f) for f in self.__dataclass_fields__)
        return Batch(*(None if x is None else x[index] for x in fields))

    def __len__(self) -> int:
        return self.obs.shape[0]


@torch.no_grad()
def proximal(model: ActorCritic, batch: Batch) -> Batch:
    """``batch`` for the decoupled PPO objective (Hilton, Cobbe and Schulman 2021, "Batch
    size-invariance for policy optimization"): the ratio is taken to the policy at the
    start of the update (proximal) and clipped there, each sample weighted by
    pi_prox / pi_behaviour. A rollout collected one update earlier (``async_rollout``)
    otherwise starts the update already far from ratio 1: on aeroengine Pipe-1 and
    Pipe-2 plain PPO had a median approx-KL of 0.08-0.10 with 51-58 % of the samples
    clipped, this objective 0.009 and 21 % (docs/training.md)."""
    mean = model.mean(batch.obs) + batch.noise
    prox = gaussian_log_prob(batch.actions, mean, model.log_std)
    fields = {name: getattr(batch, name) for name in batch.__dataclass_fields__}
    fields.update(log_probs=prox, weights=(prox - batch.log_probs).exp())
    return Batch(**fields)


def ppo_update(
    model: ActorCritic,
    optimizer: torch.optim.Optimizer,
    batch: Batch,
    config: PPOConfig,
    gen: torch.Generator,
) -> dict[str, float]:
    """``update_epochs`` passes of minibatch Adam steps on the clipped loss
    (``fpro.agents.ppo_grad``: its gradient written out, no autograd); with
    ``async_rollout`` on the decoupled objective of :func:`proximal`."""
    if config.async_rollout:
        batch = proximal(model, batch)
    actor, critic = model_chains(model)
    sums: dict[str, float] = {}
    count = 0
    for _ in range(config.update_epochs):
        order = torch.randperm(len(batch), generator=gen)
        kls = []
        for start in range(0, len(batch), config.minibatch_size):
            terms = loss_and_grads(
                model, actor, critic, batch[order[start : start + config.minibatch_size]],
                config.clip_coef, config.vf_coef, config.ent_coef,
                config.clip_vloss, config.norm_adv,
            )  # fmt: skip
            clip_gradients(model, config.max_grad_norm)
            optimizer.step()
            for name in ("policy_loss", "value_loss", "entropy", "approx_kl", "clip_frac"):
                sums[name] = sums.get(name, 0.0) + float(getattr(terms, name))
            count += 1
            kls.append(float(terms.approx_kl))
        if config.target_kl is not None and np.mean(kls) > config.target_kl:
            break
    stats = {name: total / count for name, total in sums.items()}
    var_ret = float(batch.returns.var())
    resid = float((batch.returns - batch.values).var())
    stats["explained_var"] = math.nan if var_ret == 0 else 1.0 - resid / var_ret
    stats["log_std"] = float(model.log_std.detach().mean())
    return stats


def make_optimizer(model: torch.nn.Module, learning_rate: float) -> torch.optim.Adam:
    """Adam (eps 1e-5) over ``model``'s parameters, fused into one kernel per step
    (0.13 against 0.46 ms per step for the default networks on one core, docs/benchmarks.md)."""
    try:
        return torch.optim.Adam(model.parameters(), lr=learning_rate, eps=1e-5, fused=True)
    except RuntimeError:  # a torch without the fused kernel for these tensors' device
        return torch.optim.Adam(model.parameters(), lr=learning_rate, eps=1e-5)


def actor_parameters(model: torch.nn.Module) -> list[torch.nn.Parameter]:
    """The parameters of the policy: every parameter outside ``model.critic``."""
    critic = {id(p) for p in model.critic.parameters()}
    return [p for p in model.parameters() if id(p) not in critic]


def clip_gradients(model: torch.nn.Module, max_norm: float) -> tuple[float, float]:
    """Clip the actor's and the critic's gradients to ``max_norm`` each; returns their
    norms before clipping. One joint clip would scale the actor's step by the critic's
    gradient, which is 10-100x larger on this reward (docs/training.md)."""
    actor = torch.nn.utils.clip_grad_norm_(actor_parameters(model), max_norm)
    critic = torch.nn.utils.clip_grad_norm_(model.critic.parameters(), max_norm)
    return float(actor), float(critic)
