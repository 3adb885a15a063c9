"""Experience for FPRO-PPO: rollouts of the stochastic policy with noise injection
(Section 3.3.2) and evaluations of the deterministic one, with their seeds."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from fpro.agents.config import PPOConfig
from fpro.agents.envs import BatchedCore, finished
from fpro.agents.policy import ActorCritic
from fpro.agents.ppo import Batch, compute_gae, draw_actions
from fpro.agents.returns import ReturnScaler
from fpro.errors import FproError


def derive_seed(seed: int, *keys: int) -> int:
    """A 63-bit seed for ``(seed, *keys)`` (numpy SeedSequence; independent streams)."""
    return int(np.random.SeedSequence([seed, *keys]).generate_state(2, np.uint64)[0] >> 1)


@dataclass
class Rollout:
    batch: Batch
    raw_obs: np.ndarray  # (T*B, O) for the observation statistics
    episodes: dict[str, np.ndarray]  # per finished episode: return, length, success, ...


EPISODE_STATS = ("episode_return", "episode_length", "success", "l_align", "pl_mm", "stage",
                 "end_angle_deg", "end_error_mm")  # fmt: skip


def collect_rollout(
    core: BatchedCore,
    model: ActorCritic,
    config: PPOConfig,
    gen: torch.Generator,
    seed: int,
    scaler: ReturnScaler | None = None,
) -> Rollout:
    """One rollout of ``rollout_steps`` x ``num_envs`` from freshly reset episodes; with a
    ``scaler`` the rewards are divided by the running spread of the return first."""
    steps, rows = config.rollout_steps, core.num_envs
    obs_dim, act_dim = core.obs_dim, core.act_dim
    obs_buf = np.zeros((steps, rows, obs_dim), np.float32)
    raw_buf = np.zeros((steps, rows, obs_dim), np.float32)
    act_buf = np.zeros((steps, rows, act_dim), np.float32)
    val_buf = np.zeros((steps, rows), np.float32)
    rew_buf = np.zeros((steps, rows), np.float32)
    boot_buf = np.zeros((steps, rows), np.float32)  # gamma V(final obs) of truncations
    done_buf = np.zeros((steps, rows), np.float32)
    disc_buf = np.full((steps, rows), config.gamma, np.float32)  # each step's discount
    episodes: dict[str, list[np.ndarray]] = {k: [] for k in EPISODE_STATS}

    obs = np.asarray(core.reset(seed=seed), np.float32)
    with torch.no_grad():  # every step's z and Gaussian draw at once (plain tensors)
        draws = draw_actions((steps, rows, act_dim), model.log_std, config.noise_alpha,
                             config.noise_injection, gen)  # fmt: skip
    offsets = draws.offset.numpy()
    with torch.inference_mode():
        for t in range(steps):
            raw_buf[t] = obs
            norm = model.normalizer(torch.from_numpy(obs))
            obs_buf[t] = norm.numpy()
            val_buf[t] = model.value(norm).numpy()
            actions = model.mean(norm).numpy() + offsets[t]
            act_buf[t] = actions

            obs, reward, terminated, truncated, info = core.step(np.clip(actions, -1.0, 1.0))
            obs = np.asarray(obs, np.float32)
            reward = np.asarray(reward, np.float32).copy()
            done = np.asarray(terminated, bool) | np.asarray(truncated, bool)
            cut = np.asarray(truncated, bool) & ~np.asarray(terminated, bool)
            if config.discount == "duration" and "duration" in info:
                disc_buf[t] = config.gamma ** np.asarray(info["duration"], np.float64)
            if config.bootstrap_truncated and cut.any():
                final = torch.from_numpy(np.asarray(info["final_obs"], np.float32)[cut])
                boot_buf[t, cut] = disc_buf[t, cut] * model.value(model.normalizer(final)).numpy()
            rew_buf[t] = reward
            done_buf[t] = done
            if done.any():
                for key in EPISODE_STATS:
                    values = finished(info, key, done)
                    if values is not None:
                        episodes[key].append(values.astype(np.float64))
        next_value = model.value(model.normalizer(torch.from_numpy(obs)))

    if scaler is not None:
        rew_buf = scaler.scale_rollout(rew_buf, done_buf, config.gamma)
    values = torch.from_numpy(val_buf)
    advantages, returns = compute_gae(
        torch.from_numpy(rew_buf + boot_buf), values, torch.from_numpy(done_buf),
        next_value.clone(), torch.from_numpy(disc_buf), config.gae_lambda,
    )  # fmt: skip
    n = steps * rows
    batch = Batch(
        obs=torch.from_numpy(obs_buf.reshape(n, obs_dim)),
        actions=torch.from_numpy(act_buf.reshape(n, act_dim)),
        noise=draws.noise.reshape(n, act_dim),
        log_probs=draws.log_prob.reshape(n),
        values=values.reshape(n),
        advantages=advantages.reshape(n),
        returns=returns.reshape(n),
    )
    merged = {k: np.concatenate(v) if v else np.zeros(0) for k, v in episodes.items()}
    return Rollout(batch, raw_buf.reshape(n, obs_dim), merged)


def evaluate(
    core: BatchedCore, model: ActorCritic, seed: int, max_steps: int = 10_000
) -> dict[str, float]:
    """Run the deterministic policy clip(mu) until every row finished one episode.

    Returns the mean return, success rate, l_align, end angle and end error (as
    ``fpro.env.core``), PL, length and the highest stage.
    """
    obs = core.reset(seed=seed)
    rows = core.num_envs
    seen = np.zeros(rows, bool)
    stats = {k: np.full(rows, np.nan) for k in EPISODE_STATS}
    with torch.inference_mode():
        for _ in range(max_steps):
            mean = model.mean(model.normalizer(torch.from_numpy(np.asarray(obs, np.float32))))
            obs, _, terminated, truncated, info = core.step(mean.clamp(-1.0, 1.0).numpy())
            done = np.asarray(terminated, bool) | np.asarray(truncated, bool)
            new = done & ~seen
            if new.any():
                for key in EPISODE_STATS:
                    values = finished(info, key, done)
                    if values is not None:
                        stats[key][new] = values[new[done]]
                seen |= new
            if seen.all():
                break
        else:
            raise FproError(f"evaluation episodes did not end within {max_steps} steps")
    ends = {k: float(np.mean(stats[k])) for k in ("end_angle_deg", "end_error_mm")
            if not np.isnan(stats[k]).all()}  # fmt: skip
    return {
        "return": float(np.mean(stats["episode_return"])),
        "success": float(np.mean(stats["success"])),
        "l_align": float(np.mean(stats["l_align"])),
        **ends,
        "pl_mm": float(np.mean(stats["pl_mm"])),
        "length": float(np.mean(stats["episode_length"])),
        "stage": float(np.max(stats["stage"])),
    }


def rank(metrics: dict[str, float]) -> tuple[float, float, float]:
    """Sort key of evaluations: higher success, then the lower end error (position error
    plus R_min x angle error, mm: a route that crosses the port at an angle ranks behind
    one that arrives aligned), then the lower PL. Without an end error (environments
    that do not report it) l_align takes its place."""

    def low(x: float) -> float:
        return math.inf if math.isnan(x) else x

    error = metrics.get("end_error_mm", metrics["l_align"])
    return (-metrics["success"], low(error), low(metrics["pl_mm"]))
