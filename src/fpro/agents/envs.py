"""What the agent needs of the environment: the batched-core contract and its construction.

The agent codes against :class:`BatchedCore` (met by ``fpro.env.core.BatchedRoutingCore``):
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


def routing_core_factory(scene: Any, task_name: str, env_config: Any,
                         guide: np.ndarray | None = None) -> CoreFactory:  # fmt: skip
    """A :data:`CoreFactory` building ``fpro.env.core.BatchedRoutingCore`` for one task;
    ``guide`` is the guide route of ``reward.guide = route`` (:func:`guide_route`)."""
    from fpro.env.core import BatchedRoutingCore

    def make(num_envs: int, seed: int, record_episodes: bool) -> BatchedCore:
        config = env_config.model_copy(update={"record_episodes": record_episodes})
        return BatchedRoutingCore(scene, task_name, num_envs, config=config, seed=seed,
                                  guide=guide)  # fmt: skip

    return make


def needs_guide(env_config: Any) -> bool:
    """Whether ``env_config`` rewards progress along a guide route (when given one)."""
    return env_config.reward.preset != "paper" and env_config.reward.guide != "none"


#: Spacing of the guide route's points, mm (stored with the policy, 0.01 mm rounding).
GUIDE_SPACING_MM = 2.0


#: Straight lead-out the guide route ends with, mm: room to settle onto the port's axis
#: (the closure's default, 5 mm, left the guides still turning 6-7 deg 20 mm before
#: the port, and the trained routes ended 8-10 deg off).
GUIDE_LEAD_OUT_MM = 40.0


def guide_route(scene: Any, task_name: str) -> np.ndarray:
    """The guide route (M, 3) of a task, sampled every GUIDE_SPACING_MM: the shortest
    closed search pipe (``fpro.search.reference_route``) ending in a GUIDE_LEAD_OUT_MM
    straight (the closure's own lead-out where that does not close); where no search pipe
    closes, the free-space pipe closed among the obstacles (``fpro.search.free_space_seed``:
    every start in turn, as ``fpro route`` tries them), shortened. FproError when none
    closes."""
    from fpro.errors import FproError
    from fpro.refine import ClosureConfig
    from fpro.scene import load_field
    from fpro.search import free_space_seed, reference_route, shorten_seed

    field = load_field(scene)
    configs = (ClosureConfig(min_lead_out_mm=GUIDE_LEAD_OUT_MM), ClosureConfig())
    failures = []
    fitted: dict = {}  # the second closure setting closes the same fitted searches
    for config in configs:
        try:
            path = reference_route(scene, task_name, field, config, fitted)
        except FproError as exc:
            failures.append(str(exc))
            continue
        return np.round(path.sample(GUIDE_SPACING_MM).xyz, 2)
    for config in configs:
        seed = free_space_seed(scene, task_name, field, config)
        if seed is not None and seed.closure.closed:
            shortened = shorten_seed(seed.closure, scene, task_name, field, config)
            path = (shortened if shortened.closed else seed.closure).path
            return np.round(path.sample(GUIDE_SPACING_MM).xyz, 2)
    raise FproError(f"{failures[-1]}; the free-space pipe does not close either")


def stored_guide(identity: dict[str, Any]) -> np.ndarray | None:
    """The guide route stored in a policy's or run's identity (None: trained without)."""
    guide = identity.get("guide_mm")
    return None if guide is None else np.asarray(guide, float)


def task_horizon(scene: Any, task_name: str, env_config: Any,
                 guide: np.ndarray | None = None) -> int:  # fmt: skip
    """The episode horizon (max_steps) of a task under ``env_config`` (and its guide)."""
    from fpro.env.task import RoutingTask, horizon_steps

    length = guide_length(guide) if guide is not None and needs_guide(env_config) else None
    return horizon_steps(RoutingTask.from_scene(scene, task_name), env_config, length)


def guide_length(guide: np.ndarray) -> float:
    """Length of a guide route (M, 3), mm."""
    return float(np.linalg.norm(np.diff(guide, axis=0), axis=1).sum())
