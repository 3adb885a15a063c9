"""A tiny batched environment with the routing core's contract (issue 4), for agent tests.

A point starts near the origin and must reach a goal within ``goal_radius``; actions
(B, 4) in [-1, 1] move it by ``speed * a[:3]`` (a[3] is ignored, like theta after t = 0).
Same-step autoreset, ``info["final_obs"]``, ``info["done"]`` and per-episode arrays (B,)
read at the done rows, as ``fpro.env.core.BatchedRoutingCore`` documents.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

GOAL = np.array([60.0, -40.0, 20.0])


class ToyCore:
    """Reach-the-goal point mass; obs = [pos/100, (goal - pos)/100, t/max_steps, 1]."""

    obs_dim = 8
    act_dim = 4

    def __init__(
        self, num_envs: int, seed: int = 0, max_steps: int = 64, speed: float = 4.0,
        goal_radius: float = 4.0,
    ) -> None:  # fmt: skip
        self.num_envs = num_envs
        self.max_steps = max_steps
        self.speed = speed
        self.goal_radius = goal_radius
        self.rng = np.random.default_rng(seed)
        self.pos = np.zeros((num_envs, 3))
        self.t = np.zeros(num_envs, np.int64)
        self.ret = np.zeros(num_envs)
        self.pl = np.zeros(num_envs)

    def _reset_rows(self, rows: np.ndarray) -> None:
        self.pos[rows] = self.rng.uniform(-5.0, 5.0, (int(rows.sum()), 3))
        self.t[rows] = 0
        self.ret[rows] = 0.0
        self.pl[rows] = 0.0

    def _obs(self) -> np.ndarray:
        rel = (GOAL - self.pos) / 100.0
        time = (self.t / self.max_steps)[:, None]
        ones = np.ones((self.num_envs, 1))
        return np.concatenate([self.pos / 100.0, rel, time, ones], axis=1).astype(np.float32)

    def reset(self, seed: int | None = None) -> np.ndarray:
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self._reset_rows(np.ones(self.num_envs, bool))
        return self._obs()

    def step(self, actions: np.ndarray) -> tuple[Any, ...]:
        actions = np.clip(np.nan_to_num(np.asarray(actions, np.float64)), -1.0, 1.0)
        before = np.linalg.norm(GOAL - self.pos, axis=1)
        move = self.speed * actions[:, :3]
        self.pos += move
        self.pl += np.linalg.norm(move, axis=1)
        self.t += 1
        after = np.linalg.norm(GOAL - self.pos, axis=1)
        success = after < self.goal_radius
        reward = 0.1 * (before - after) - 0.05 + 5.0 * success
        self.ret += reward
        terminated = success
        truncated = (self.t >= self.max_steps) & ~terminated
        done = terminated | truncated
        info: dict[str, Any] = {"done": done, "final_obs": self._obs()}
        info["episode_return"] = self.ret.copy()
        info["episode_length"] = self.t.astype(np.float64)
        info["success"] = success.astype(np.float64)
        info["l_align"] = after / 100.0
        info["pl_mm"] = self.pl.copy()
        info["collided"] = np.zeros(self.num_envs)
        info["mvr_percent"] = np.zeros(self.num_envs)
        info["stage"] = np.where(success, 3.0, np.where(after < 30.0, 2.0, 1.0))
        if done.any():
            self._reset_rows(done)
        return self._obs(), reward.astype(np.float32), terminated, truncated, info


def toy_factory(num_envs: int, seed: int, record_episodes: bool) -> ToyCore:
    return ToyCore(num_envs, seed)


TOY_IDENTITY = {"scene": "toy", "task": "reach", "obs_dim": ToyCore.obs_dim}


@pytest.fixture
def toy():
    """(factory, identity) of the toy core, for ``fpro.agents.trainer.train_core``."""
    return toy_factory, dict(TOY_IDENTITY)


@pytest.fixture
def toy_core_cls():
    return ToyCore
