"""Gaussian actor-critic of FPRO-PPO (Eq. 24) and the inference-only :class:`Policy`.

Actions: the policy is N(mu(o), diag(sigma^2)) with a state-independent, learned log sigma.
Samples are *clipped* to [-1, 1] when sent to the environment while the unclipped sample is
kept for the log-probabilities (CleanRL's choice). Tanh squashing was not used: it needs a
Jacobian correction and pushes mu to large values near the bounds, where the env's scaled
ranges (Delta s in (0, s_max], kappa, tau within Eq. 19-20) already saturate.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from fpro.agents.checkpoint import POLICY_FORMAT, load_torch_file
from fpro.env.config import EnvConfig
from fpro.errors import FproError

#: 0.5 * log(2 pi), the constant of the Gaussian log-density.
_HALF_LOG_2PI = 0.5 * math.log(2.0 * math.pi)


def mlp(sizes: Sequence[int], out_gain: float) -> nn.Sequential:
    """Tanh MLP with orthogonal initialisation (gain sqrt 2 inside, ``out_gain`` at the end)."""
    layers: list[nn.Module] = []
    for i, (n_in, n_out) in enumerate(itertools.pairwise(sizes)):
        last = i == len(sizes) - 2
        linear = nn.Linear(n_in, n_out)
        nn.init.orthogonal_(linear.weight, out_gain if last else math.sqrt(2.0))
        nn.init.zeros_(linear.bias)
        layers.append(linear)
        if not last:
            layers.append(nn.Tanh())
    return nn.Sequential(*layers)


class ObsNormalizer(nn.Module):
    """Running mean and variance of observations (parallel Welford update), kept as buffers.

    With ``enabled=False`` it is the identity, so checkpoints have the same keys either way.
    """

    def __init__(self, obs_dim: int, enabled: bool, clip: float = 10.0) -> None:
        super().__init__()
        self.enabled = enabled
        self.clip = clip
        self.register_buffer("mean", torch.zeros(obs_dim, dtype=torch.float64))
        self.register_buffer("var", torch.ones(obs_dim, dtype=torch.float64))
        self.register_buffer("count", torch.tensor(1e-4, dtype=torch.float64))

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        if not self.enabled:
            return obs
        scaled = (obs - self.mean.float()) / torch.sqrt(self.var.float() + 1e-8)
        return scaled.clamp(-self.clip, self.clip)

    @torch.no_grad()
    def update(self, obs: torch.Tensor) -> None:
        """Merge the statistics of a batch ``obs`` (N, obs_dim)."""
        if not self.enabled:
            return
        batch = obs.reshape(-1, obs.shape[-1]).double()
        b_mean, b_var, b_count = batch.mean(0), batch.var(0, unbiased=False), batch.shape[0]
        delta = b_mean - self.mean
        total = self.count + b_count
        m2 = self.var * self.count + b_var * b_count + delta**2 * self.count * b_count / total
        self.mean += delta * b_count / total
        self.var.copy_(m2 / total)
        self.count.copy_(total)


class ActorCritic(nn.Module):
    """mu(o) and V(o): separate tanh MLPs (Table 1: 2 x 128) and a learned log sigma."""

    def __init__(
        self,
        obs_dim: int,
        act_dim: int,
        hidden_sizes: Sequence[int] = (128, 128),
        init_log_std: float = -1.0,
        norm_obs: bool = False,
        critic_hidden_sizes: Sequence[int] | None = None,
    ) -> None:
        super().__init__()
        self.obs_dim, self.act_dim = obs_dim, act_dim
        self.normalizer = ObsNormalizer(obs_dim, enabled=norm_obs)
        self.actor_mean = mlp([obs_dim, *hidden_sizes, act_dim], out_gain=0.01)
        critic_sizes = hidden_sizes if critic_hidden_sizes is None else critic_hidden_sizes
        self.critic = mlp([obs_dim, *critic_sizes, 1], out_gain=1.0)
        self.log_std = nn.Parameter(torch.full((act_dim,), float(init_log_std)))

    def mean(self, obs: torch.Tensor) -> torch.Tensor:
        """Policy mean mu (B, act_dim) of normalised observations (B, obs_dim)."""
        return self.actor_mean(obs)

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        """State value V (B,) of normalised observations (B, obs_dim)."""
        return self.critic(obs).squeeze(-1)

    def actor_modules(self) -> tuple[nn.Module, ...]:
        """The modules that ``mean`` applies in order (``fpro.agents.ppo_grad``)."""
        return (self.actor_mean,)


def gaussian_log_prob(
    actions: torch.Tensor, mean: torch.Tensor, log_std: torch.Tensor
) -> torch.Tensor:
    """log N(actions; mean, diag(exp(log_std)^2)) summed over the action axis -> (B,)."""
    z = (actions - mean) * torch.exp(-log_std)
    return standard_log_prob(z.square(), log_std)


def standard_log_prob(z2: torch.Tensor, log_std: torch.Tensor) -> torch.Tensor:
    """The diagonal Gaussian's log-density from the squared standardised residuals
    z2 = ((x - mean) / sigma)^2 (B, A), summed over the action axis -> (B,)."""
    return (-0.5 * z2 - log_std - _HALF_LOG_2PI).sum(-1)


def gaussian_entropy(log_std: torch.Tensor) -> torch.Tensor:
    """Entropy of the diagonal Gaussian: sum(log sigma + 0.5 log(2 pi e)) (sigma state-free)."""
    return (log_std + 0.5 + _HALF_LOG_2PI).sum()


def identity_env_config(identity: dict[str, Any]) -> EnvConfig:
    """The ``EnvConfig`` stored in a policy's or a run's ``identity`` (the one place that
    parses it: older files without the newer fields read as they were trained,
    ``EnvConfig.from_stored``)."""
    return EnvConfig.from_stored(identity["env_config"])


class Policy:
    """A trained policy for inference: observations in, actions in [-1, 1]^4 out.

    ``identity`` records what it was trained on (scene, task, obs/act sizes, env config).
    """

    def __init__(self, model: ActorCritic, identity: dict[str, Any]) -> None:
        self.model = model.eval()
        self.identity = identity

    @property
    def env_config(self) -> EnvConfig:
        """The environment settings the policy was trained with (typed)."""
        return identity_env_config(self.identity)

    @property
    def obs_dim(self) -> int:
        return self.model.obs_dim

    @property
    def act_dim(self) -> int:
        return self.model.act_dim

    def act(
        self,
        obs: np.ndarray,
        deterministic: bool = True,
        generator: torch.Generator | None = None,
    ) -> np.ndarray:
        """Actions (B, act_dim) float32 in [-1, 1] for ``obs`` (B, obs_dim) or (obs_dim,).

        Deterministic: clip(mu). Otherwise a sample of N(mu, sigma^2), clipped.
        """
        obs = np.asarray(obs, dtype=np.float32)
        single = obs.ndim == 1
        batch = obs[None] if single else obs
        if batch.shape[-1] != self.obs_dim:
            raise ValueError(f"observation size {batch.shape[-1]} != policy's {self.obs_dim}")
        with torch.inference_mode():
            mean = self.model.mean(self.model.normalizer(torch.from_numpy(batch)))
            if not deterministic:
                noise = torch.randn(mean.shape, generator=generator)
                mean = mean + torch.exp(self.model.log_std) * noise
            actions = mean.clamp(-1.0, 1.0).numpy()
        return actions[0] if single else actions


def critic_sizes(config: dict[str, Any]) -> tuple[int, ...] | None:
    """The critic's hidden sizes stored in a policy's or checkpoint's ``config`` (None: the
    actor's; files written before the setting existed have none)."""
    sizes = config.get("critic_hidden_sizes")
    return None if sizes is None else tuple(sizes)


def load_policy(file: str | Path) -> Policy:
    """Load ``policy.pt`` (``torch.load(weights_only=True)``); FproError if corrupt or foreign."""
    data = load_torch_file(file, POLICY_FORMAT)
    try:
        config = data["config"]
        model = ActorCritic(
            int(data["obs_dim"]),
            int(data["act_dim"]),
            tuple(config["hidden_sizes"]),
            float(config["init_log_std"]),
            bool(config["norm_obs"]),
            critic_sizes(config),
        )
        model.load_state_dict(data["model"])
        identity = dict(data["identity"])
    except (KeyError, TypeError, ValueError, RuntimeError) as exc:
        raise FproError(f"{file}: damaged fpro policy ({type(exc).__name__}: {exc})") from exc
    return Policy(model, identity)
