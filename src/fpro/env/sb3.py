"""Stable-Baselines3 ``VecEnv`` over the batched core (for SB3's PPO and friends).

SB3's conventions: ``dones = terminated | truncated``; the core's SAME_STEP autoreset is
what SB3 expects (the returned observation of a done row starts the next episode); a
done row's info holds ``terminal_observation``, ``TimeLimit.truncated`` (truncated and
not terminated, so SB3 bootstraps the value), ``is_success`` and ``episode`` (``r``,
``l``, as ``Monitor`` would write it) plus the episode statistics of
``fpro.env.gym.INFO_KEYS``. Rows that are not done get an empty info dict. SB3's API
wants a list of B dicts, so building them is the one loop over the batch here.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvStepReturn

from fpro.env.config import EnvConfig
from fpro.env.core import BatchedRoutingCore
from fpro.env.gym import INFO_KEYS, as_config, make_spaces


class SB3RoutingVecEnv(VecEnv):
    """``num_envs`` episodes of ``pipe`` in ``scene`` as one SB3 VecEnv."""

    def __init__(
        self,
        scene: Any = "aeroengine",
        pipe: str = "Pipe-1",
        num_envs: int = 1,
        config: EnvConfig | dict[str, Any] | str | Path | None = None,
        seed: int | None = None,
        *,
        field: Any = None,
    ) -> None:
        self.core = BatchedRoutingCore(scene, pipe, num_envs, as_config(config), seed, field=field)
        self.render_mode = None
        obs_space, act_space = make_spaces(self.core)
        super().__init__(self.core.num_envs, obs_space, act_space)
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        seed = self._seeds[0]
        obs = self.core.reset(seed=seed)
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float32).reshape(self.num_envs, -1)

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_wait() called without step_async()")
        obs, reward, terminated, truncated, info = self.core.step(self._actions)
        self._actions = None
        done = info["done"]
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(done):
            row = {key: info[key][i].item() for key in INFO_KEYS}
            row["terminal_observation"] = info["final_obs"][i]
            row["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            row["is_success"] = bool(info["success"][i])
            row["episode"] = {"r": row["episode_return"], "l": row["episode_length"]}
            infos[i] = row
        return obs, reward.astype(np.float32), done.copy(), infos

    def close(self) -> None:
        """Nothing to release (one process, no files)."""

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        value = (
            getattr(self, attr_name)
            if attr_name == "render_mode"
            else getattr(self.core, attr_name)
        )
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        setattr(self.core, attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:  # fmt: skip
        result = getattr(self.core, method_name)(*method_args, **method_kwargs)
        return [result for _ in self._get_indices(indices)]

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None for _ in range(self.num_envs)]

    def _get_indices(self, indices: VecEnvIndices) -> Iterable[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return indices


def silent_logger() -> Any:
    """An SB3 logger that writes nothing: SB3's default one creates an empty folder under
    the system temp directory on every ``learn`` even with ``verbose=0``."""
    from stable_baselines3.common.logger import Logger

    return Logger(folder=None, output_formats=[])
