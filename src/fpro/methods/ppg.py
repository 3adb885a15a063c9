"""Phasic Policy Gradient (PPG, Cobbe et al. 2021) for the Frenet routing MDP (Section 4.3).

No maintained library ships PPG for continuous actions, so it is written here, following
the structure of CleanRL's ``ppg_procgen.py`` with a Gaussian policy:

- **policy phase**: ``n_iteration`` (N_pi) PPO iterations. Each is FPRO-PPO's own rollout
  and clipped update (``fpro.agents.trainer``) on the same batched core, without noise
  injection, so PPG and FPRO differ by the auxiliary phase only. The rollouts' observations
  and value targets are kept in the auxiliary buffer.
- **auxiliary phase**, every N_pi iterations: ``e_auxiliary`` epochs over the buffer, each
  minibatch minimising ``L_aux + beta_clone * KL(pi_old || pi) + L_value``: the auxiliary
  value head on the policy trunk distils the value targets (``L_aux``), the KL between the
  Normal distributions before the phase and now (``torch.distributions``) is the
  behavioural-cloning term that keeps the policy, and ``L_value`` gives the separate value
  network its extra epochs.

The best deterministic policy seen during training is kept, evaluated and ranked as FPRO's
trainer does (success, then l_align, then PL), then measured raw and after ``fpro.refine``.
Files in the run folder: ``policy.pt`` (best policy), ``progress.csv``, ``refined_path.json``.
A rerun starts over (no checkpoint).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from pydantic import BaseModel, ConfigDict, Field
from torch import nn
from torch.distributions import Normal, kl_divergence

from fpro.agents.checkpoint import save_torch_file
from fpro.agents.config import PPOConfig
from fpro.agents.envs import routing_core_factory
from fpro.agents.policy import ObsNormalizer, mlp
from fpro.agents.ppo import make_optimizer, ppo_update
from fpro.agents.returns import ReturnScaler
from fpro.agents.rollout import collect_rollout, derive_seed, evaluate, rank
from fpro.agents.run_files import POLICY_FILE, PROGRESS_FILE
from fpro.agents.threads import torch_threads
from fpro.env.config import EnvConfig
from fpro.io import atomic_write_text, csv_text
from fpro.methods.fpro import frenet_result
from fpro.methods.result import MethodResult
from fpro.scene import Scene

POLICY_FORMAT = "fpro-ppg-policy"
COLUMNS = (
    "update", "steps", "wall_s", "steps_per_s", "lr", "episodes", "mean_return",
    "success_rate", "mean_l_align", "eval_return", "eval_success", "eval_l_align",
    "eval_pl_mm", "best_success", "best_l_align", "best_pl_mm", "policy_loss",
    "value_loss", "approx_kl", "aux_kl", "aux_value_loss", "aux_real_value_loss",
)  # fmt: skip


def _policy_phase_default() -> PPOConfig:
    return PPOConfig(noise_injection=False)


class PPGConfig(BaseModel):
    """PPG's hyper-parameters: the policy phase is a ``PPOConfig`` (Table 1 values, no noise
    injection), the auxiliary phase has CleanRL's E_aux = 6 and beta_clone = 1.

    N_pi is 8 instead of CleanRL's 32, chosen when one iteration was 16,384 steps (32 would
    have given fewer than one auxiliary phase in a short bench). An iteration is now
    ``num_envs`` rows x the task's horizon, so a phase comes every 8 x 32 x horizon steps.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    ppo: PPOConfig = Field(default_factory=_policy_phase_default)
    n_iteration: int = Field(8, gt=0, description="N_pi: policy iterations per phase")
    e_auxiliary: int = Field(6, gt=0, description="E_aux: epochs of the auxiliary phase")
    beta_clone: float = Field(1.0, ge=0, description="weight of KL(pi_old || pi)")
    aux_minibatch_size: int = Field(2048, gt=0, description="samples per auxiliary step")


class PPGActorCritic(nn.Module):
    """A policy trunk with the mean head and the auxiliary value head, a separate value
    network, and a state-independent log sigma (tanh MLPs, Table 1 sizes).

    The attributes ``normalizer``, ``mean``, ``value`` and ``log_std`` are those of
    ``fpro.agents.policy.ActorCritic``, so FPRO-PPO's rollout and update apply unchanged.
    """

    def __init__(
        self,
        obs_dim: int,
        act_dim: int,
        hidden_sizes: tuple[int, ...] = (128, 128),
        init_log_std: float = -0.5,
        norm_obs: bool = False,
    ) -> None:
        super().__init__()
        self.obs_dim, self.act_dim = obs_dim, act_dim
        self.normalizer = ObsNormalizer(obs_dim, enabled=norm_obs)
        self.trunk = nn.Sequential(mlp([obs_dim, *hidden_sizes], math.sqrt(2.0)), nn.Tanh())
        self.mean_head = mlp([hidden_sizes[-1], act_dim], out_gain=0.01)
        self.aux_head = mlp([hidden_sizes[-1], 1], out_gain=1.0)
        self.critic = mlp([obs_dim, *hidden_sizes, 1], out_gain=1.0)
        self.log_std = nn.Parameter(torch.full((act_dim,), float(init_log_std)))

    def mean(self, obs: torch.Tensor) -> torch.Tensor:
        """Policy mean mu (B, act_dim) of normalised observations."""
        return self.mean_head(self.trunk(obs))

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        """The value network's V (B,)."""
        return self.critic(obs).squeeze(-1)

    def actor_modules(self) -> tuple[nn.Module, ...]:
        """The modules that ``mean`` applies in order (``fpro.agents.ppo_grad``)."""
        return (self.trunk, self.mean_head)

    def aux_value(self, obs: torch.Tensor) -> torch.Tensor:
        """The auxiliary value head on the policy trunk (B,)."""
        return self.aux_head(self.trunk(obs)).squeeze(-1)


@dataclass
class AuxStats:
    """What one auxiliary phase did: KL per minibatch, losses per epoch (means)."""

    kl: list[float] = field(default_factory=list)
    aux_value_loss: list[float] = field(default_factory=list)
    value_loss: list[float] = field(default_factory=list)


def auxiliary_phase(
    model: PPGActorCritic,
    optimizer: torch.optim.Optimizer,
    obs: torch.Tensor,
    returns: torch.Tensor,
    config: PPGConfig,
    gen: torch.Generator,
) -> AuxStats:
    """``e_auxiliary`` epochs of ``L_aux + beta_clone KL(pi_old || pi) + L_value`` on the
    buffer (``obs`` normalised (N, O), value targets ``returns`` (N,))."""
    with torch.no_grad():
        old = Normal(model.mean(obs), torch.exp(model.log_std).expand(len(obs), -1))
    stats = AuxStats()
    n, size = len(obs), config.aux_minibatch_size
    for _ in range(config.e_auxiliary):
        order = torch.randperm(n, generator=gen)
        aux_sum = value_sum = 0.0
        count = 0
        for start in range(0, n, size):
            idx = order[start : start + size]
            new = Normal(model.mean(obs[idx]), torch.exp(model.log_std))
            kl = kl_divergence(Normal(old.loc[idx], old.scale[idx]), new).sum(-1).mean()
            aux_loss = 0.5 * (model.aux_value(obs[idx]) - returns[idx]).square().mean()
            value_loss = 0.5 * (model.value(obs[idx]) - returns[idx]).square().mean()
            loss = aux_loss + config.beta_clone * kl + value_loss
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            nn.utils.clip_grad_norm_(model.parameters(), config.ppo.max_grad_norm)
            optimizer.step()
            stats.kl.append(float(kl.detach()))
            aux_sum += float(aux_loss.detach())
            value_sum += float(value_loss.detach())
            count += 1
        stats.aux_value_loss.append(aux_sum / count)
        stats.value_loss.append(value_sum / count)
    return stats


def _mean(values: np.ndarray) -> float:
    return float(values.mean()) if values.size else math.nan


@dataclass
class PPGRun:
    """A finished training: the best policy's weights and evaluation, and the log."""

    model: PPGActorCritic
    best: dict[str, float]
    steps: int
    wall_s: float
    rows: list[dict[str, float]]


def train_ppg(
    scene: Any, pipe: str, config: PPGConfig, out_dir: Path, env_config: EnvConfig
) -> PPGRun:
    """Train PPG on ``pipe`` of ``scene``; ``model`` holds the best policy at the end."""
    ppo = config.ppo
    seed = ppo.seed
    make_core = routing_core_factory(scene, pipe, env_config)
    torch.manual_seed(seed)
    core = make_core(ppo.num_envs, derive_seed(seed, 0), False)
    eval_core = make_core(ppo.eval_episodes, derive_seed(seed, 1), False)
    ppo = ppo.with_horizon(core.max_steps)
    scaler = ReturnScaler() if ppo.norm_reward else None
    model = PPGActorCritic(core.obs_dim, core.act_dim, ppo.hidden_sizes, ppo.init_log_std,
                           ppo.norm_obs)  # fmt: skip
    optimizer = make_optimizer(model, ppo.learning_rate)
    gen = torch.Generator()
    buffer_obs: list[torch.Tensor] = []
    buffer_returns: list[torch.Tensor] = []
    rows: list[dict[str, float]] = []
    best: dict[str, float] | None = None
    best_state: dict[str, torch.Tensor] | None = None
    aux = AuxStats()
    start = time.perf_counter()
    num_updates = ppo.num_updates
    for update in range(num_updates):
        tick = time.perf_counter()
        lr = ppo.learning_rate * ((1.0 - update / num_updates) if ppo.anneal_lr else 1.0)
        for group in optimizer.param_groups:
            group["lr"] = lr
        gen.manual_seed(derive_seed(seed, 2, update))
        rollout = collect_rollout(core, model, ppo, gen, derive_seed(seed, 3, update), scaler)
        raw = torch.from_numpy(rollout.raw_obs)
        model.normalizer.update(raw)
        losses = ppo_update(model, optimizer, rollout.batch, ppo, gen)
        buffer_obs.append(raw)
        buffer_returns.append(rollout.batch.returns)
        if (update + 1) % config.n_iteration == 0:
            obs = model.normalizer(torch.cat(buffer_obs))
            aux = auxiliary_phase(model, optimizer, obs, torch.cat(buffer_returns), config, gen)
            buffer_obs, buffer_returns = [], []

        evaluation: dict[str, float] = {}
        if (update + 1) % ppo.eval_interval == 0 or update == num_updates - 1:
            evaluation = evaluate(eval_core, model, derive_seed(seed, 4))
            if best is None or rank(evaluation) < rank(best):
                best = {**evaluation, "update": update + 1,
                        "steps": (update + 1) * ppo.batch_size}  # fmt: skip
                best_state = {k: v.clone() for k, v in model.state_dict().items()}
                save_torch_file(out_dir / POLICY_FILE, POLICY_FORMAT, {
                    "model": best_state, "obs_dim": model.obs_dim, "act_dim": model.act_dim,
                    "config": config.model_dump(mode="json"),
                    "env_config": env_config.model_dump(mode="json"),
                })  # fmt: skip
        episodes = rollout.episodes
        nan = math.nan
        bs = best or {}
        rows.append({
            "update": update + 1, "steps": (update + 1) * ppo.batch_size,
            "wall_s": time.perf_counter() - start,
            "steps_per_s": ppo.batch_size / max(time.perf_counter() - tick, 1e-12), "lr": lr,
            "episodes": float(episodes["episode_return"].size),
            "mean_return": _mean(episodes["episode_return"]),
            "success_rate": _mean(episodes["success"]), "mean_l_align": _mean(episodes["l_align"]),
            "eval_return": evaluation.get("return", nan),
            "eval_success": evaluation.get("success", nan),
            "eval_l_align": evaluation.get("l_align", nan),
            "eval_pl_mm": evaluation.get("pl_mm", nan),
            "best_success": bs.get("success", nan), "best_l_align": bs.get("l_align", nan),
            "best_pl_mm": bs.get("pl_mm", nan),
            "policy_loss": losses["policy_loss"], "value_loss": losses["value_loss"],
            "approx_kl": losses["approx_kl"],
            "aux_kl": float(np.mean(aux.kl)) if aux.kl else nan,
            "aux_value_loss": aux.aux_value_loss[-1] if aux.aux_value_loss else nan,
            "aux_real_value_loss": aux.value_loss[-1] if aux.value_loss else nan,
        })  # fmt: skip
        atomic_write_text(out_dir / PROGRESS_FILE, csv_text(rows, COLUMNS))
    assert best is not None and best_state is not None, "the last update always evaluates"
    model.load_state_dict(best_state)
    return PPGRun(model, best, int(rows[-1]["steps"]), rows[-1]["wall_s"], rows)


class PPGMethod:
    """A ``MethodFn`` training PPG with ``config`` (budget and seed from the bench)."""

    def __init__(self, config: PPGConfig | None = None) -> None:
        self.config = config if config is not None else PPGConfig()

    def __call__(
        self, scene: Scene, pipe: str, seed: int, steps: int, out_dir: Path
    ) -> MethodResult:
        out_dir = Path(out_dir)
        ppo = PPOConfig(**{**self.config.ppo.model_dump(), "total_steps": steps, "seed": seed})
        config = self.config.model_copy(update={"ppo": ppo})
        env_config = EnvConfig()
        with torch_threads(ppo.torch_threads):
            run = train_ppg(scene, pipe, config, out_dir, env_config)
        model = run.model.eval()

        def act(obs: np.ndarray) -> np.ndarray:
            with torch.inference_mode():
                tensor = model.normalizer(torch.from_numpy(np.asarray(obs, np.float32)))
                return model.mean(tensor).clamp(-1.0, 1.0).numpy()

        return frenet_result(
            "ppg", scene, pipe, seed=seed, steps=run.steps, wall_s=run.wall_s, act=act,
            env_config=env_config, out_dir=out_dir, progress_csv=out_dir / PROGRESS_FILE,
        )  # fmt: skip


ppg = PPGMethod()
