"""The pieces of FPRO-PPO: noise-injected sampling, GAE(lambda) and the clipped loss.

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
from fpro.agents.policy import ActorCritic, gaussian_entropy, gaussian_log_prob


@dataclass
class Sample:
    """One batched draw of the noise-injected Gaussian policy."""

    actions: torch.Tensor  # (B, A) unclipped sample, stored for the log-probabilities
    noise: torch.Tensor  # (B, A) z, zeros without noise injection
    log_prob: torch.Tensor  # (B,) log N(actions; mu + z, sigma^2)


def sample_actions(
    mean: torch.Tensor,
    log_std: torch.Tensor,
    alpha: float,
    noise_injection: bool,
    generator: torch.Generator,
) -> Sample:
    """Draw z ~ U(-alpha, alpha) (or 0) and a ~ N(mean + z, exp(log_std)^2) (Eq. 24)."""
    if noise_injection and alpha > 0:
        noise = (2.0 * torch.rand(mean.shape, generator=generator) - 1.0) * alpha
    else:
        noise = torch.zeros_like(mean)
    perturbed = mean + noise
    actions = perturbed + torch.exp(log_std) * torch.randn(mean.shape, generator=generator)
    return Sample(actions, noise, gaussian_log_prob(actions, perturbed, log_std))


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

    def __getitem__(self, index: torch.Tensor) -> Batch:
        return Batch(*(getattr(self, f)[index] for f in self.__dataclass_fields__))

    def __len__(self) -> int:
        return self.obs.shape[0]


@dataclass
class LossTerms:
    """The differentiable ``loss`` and its detached parts for logging."""

    loss: torch.Tensor
    policy_loss: torch.Tensor
    value_loss: torch.Tensor
    entropy: torch.Tensor
    approx_kl: torch.Tensor
    clip_frac: torch.Tensor


def ppo_loss(
    model: ActorCritic,
    batch: Batch,
    clip_coef: float,
    vf_coef: float,
    ent_coef: float,
    clip_vloss: bool,
    norm_adv: bool,
) -> LossTerms:
    """Clipped surrogate + value loss - entropy bonus on one minibatch.

    The new log-probability is evaluated under N(mu_new(o) + z, sigma_new^2) with the
    stored z (Section 3.3.2); with z = 0 this is plain PPO.
    """
    mean = model.mean(batch.obs) + batch.noise
    new_log_prob = gaussian_log_prob(batch.actions, mean, model.log_std)
    log_ratio = new_log_prob - batch.log_probs
    ratio = log_ratio.exp()

    adv = batch.advantages
    if norm_adv and adv.numel() > 1:
        adv = (adv - adv.mean()) / (adv.std() + 1e-8)
    pg_loss = torch.max(-adv * ratio, -adv * ratio.clamp(1.0 - clip_coef, 1.0 + clip_coef)).mean()

    new_value = model.value(batch.obs)
    if clip_vloss:
        clipped = batch.values + (new_value - batch.values).clamp(-clip_coef, clip_coef)
        worst = torch.max((new_value - batch.returns).square(), (clipped - batch.returns).square())
        v_loss = 0.5 * worst.mean()
    else:
        v_loss = 0.5 * (new_value - batch.returns).square().mean()

    entropy = gaussian_entropy(model.log_std)
    with torch.no_grad():
        approx_kl = ((ratio - 1.0) - log_ratio).mean()
        clip_frac = ((ratio - 1.0).abs() > clip_coef).float().mean()
    loss = pg_loss + vf_coef * v_loss - ent_coef * entropy
    return LossTerms(
        loss, pg_loss.detach(), v_loss.detach(), entropy.detach(), approx_kl, clip_frac
    )


def ppo_update(
    model: ActorCritic,
    optimizer: torch.optim.Optimizer,
    batch: Batch,
    config: PPOConfig,
    gen: torch.Generator,
) -> dict[str, float]:
    """``update_epochs`` passes of minibatch Adam steps on the clipped loss."""
    sums: dict[str, float] = {}
    count = 0
    for _ in range(config.update_epochs):
        order = torch.randperm(len(batch), generator=gen)
        kls = []
        for start in range(0, len(batch), config.minibatch_size):
            terms = ppo_loss(
                model, batch[order[start : start + config.minibatch_size]],
                config.clip_coef, config.vf_coef, config.ent_coef,
                config.clip_vloss, config.norm_adv,
            )  # fmt: skip
            optimizer.zero_grad(set_to_none=True)
            terms.loss.backward()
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
