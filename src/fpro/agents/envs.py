"""What the agent needs of the environment: the batched-core contract and its construction.

The agent codes against :class:`BatchedCore` (issue 4's ``fpro.env.core.BatchedRoutingCore``):
``reset(seed) -> obs (B, O)`` and ``step(actions (B, 4)) -> obs, reward, terminated,
truncated, info`` with same-step autoreset; ``info["done"]`` marks finished rows,
``info["final_obs"]`` holds their last observation, and per-episode statistics of finished
rows sit under ``info["episode_return"]``, ``["success"]``, ``["l_align"]``, ... either as
(B,) arrays read at the done rows or as compact arrays of the done rows.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from fpro.errors import FproError


class BatchedCore(Protocol):
    num_envs: int
    obs_dim: int
    act_dim: int

    def reset(self, seed: int | None = None) -> np.ndarray: ...

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]: ...


#: (num_envs, seed, record_episodes) -> a batched core.
CoreFactory = Callable[[int, int, bool], BatchedCore]


def finished(info: dict[str, Any], key: str, done: np.ndarray) -> np.ndarray | None:
    """The values of ``info[key]`` for the finished rows ``done`` (B,) bool, or None."""
    if key not in info:
        return None
    values = np.asarray(info[key])
    if values.shape[:1] == done.shape:
        return values[done]
    if values.shape[0] == int(done.sum()):
        return values
    raise FproError(f"environment info[{key!r}] has shape {values.shape} for {done.shape} rows")


def resolve_scene(scene: Any) -> tuple[Any, str]:
    """A loaded scene and its identity (built-in name or file path) from a name, path or Scene."""
    from fpro.scene import load_scene

    if isinstance(scene, str | Path):
        return load_scene(scene), str(scene)
    name = getattr(scene, "name", None)
    return scene, str(name) if name else "<in-memory scene>"


def routing_core_factory(scene: Any, task_name: str, env_config: Any) -> CoreFactory:
    """A :data:`CoreFactory` building ``fpro.env.core.BatchedRoutingCore`` for one task."""
    from fpro.env.core import BatchedRoutingCore

    def make(num_envs: int, seed: int, record_episodes: bool) -> BatchedCore:
        config = env_config.model_copy(update={"record_episodes": record_episodes})
        return BatchedRoutingCore(scene, task_name, num_envs, config=config, seed=seed)

    return make


def task_horizon(scene: Any, task_name: str, env_config: Any) -> int:
    """The episode horizon (max_steps) of a task under ``env_config``."""
    from fpro.env.task import RoutingTask, horizon_steps

    return horizon_steps(RoutingTask.from_scene(scene, task_name), env_config)
