"""Gymnasium fronts of the batched core: one ``gymnasium.Env`` and one ``VectorEnv``.

``FrenetRoutingEnv`` is ``fpro/FrenetRouting-v0`` (``gymnasium.make(ENV_ID,
scene="aeroengine", pipe="Pipe-1")``): one episode, no autoreset, the terminal step
returns the episode's last observation. ``FrenetRoutingVectorEnv`` is the batched core
behind Gymnasium's vector API (``gymnasium.make_vec(ENV_ID, num_envs=B,
vectorization_mode="vector_entry_point", ...)``) with autoreset mode SAME_STEP, and its
infos laid out as ``SyncVectorEnv(..., autoreset_mode=SAME_STEP)`` of single envs lays
them out: step keys masked by ``~done``, ``final_obs`` (object array) and
``final_info`` (the finished rows' step info) masked by ``done``.

Step info keys (single env, every step; running values of the episode):
``stage`` (0 startup .. 4 success, the maximum reached), ``invalid_action``,
``collision`` (this step's segment), ``episode_return``, ``episode_length``,
``success``, ``l_align``, ``pl_mm``, ``collided``, ``mvr_percent``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from fpro.env.config import EnvConfig
from fpro.env.core import ACT_DIM, BatchedRoutingCore
from fpro.env.episode import EpisodeResult
from fpro.env.render import RouteRenderer
from fpro.geometry.frenet import integrate_profile, rotate_frame_about_tangent

INFO_KEYS = (
    "stage",
    "invalid_action",
    "collision",
    "episode_return",
    "episode_length",
    "success",
    "l_align",
    "pl_mm",
    "collided",
    "mvr_percent",
)
#: Sample spacing of the rendered centre line, mm.
RENDER_SPACING_MM = 2.0


def as_config(config: EnvConfig | dict[str, Any] | str | Path | None) -> EnvConfig:
    """An EnvConfig from itself, a mapping, a YAML file path, or None (defaults)."""
    if config is None:
        return EnvConfig()
    if isinstance(config, EnvConfig):
        return config
    if isinstance(config, str | Path):
        return EnvConfig.from_yaml(config)
    return EnvConfig.from_dict(config)


def make_spaces(core: BatchedRoutingCore) -> tuple[spaces.Box, spaces.Box]:
    obs = spaces.Box(core.obs_low, core.obs_high, (core.obs_dim,), np.float32)
    act = spaces.Box(-1.0, 1.0, (ACT_DIM,), np.float32)
    return obs, act


class FrenetRoutingEnv(gym.Env[np.ndarray, np.ndarray]):
    """One routing episode of ``pipe`` in ``scene`` (Section 3.3); see the module doc."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 8}  # noqa: RUF012 - gym API

    def __init__(
        self,
        scene: Any = "aeroengine",
        pipe: str = "Pipe-1",
        config: EnvConfig | dict[str, Any] | str | Path | None = None,
        render_mode: str | None = None,
        *,
        field: Any = None,
    ) -> None:
        cfg = as_config(config)
        if render_mode is not None:
            if render_mode not in self.metadata["render_modes"]:
                raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}")
            cfg = cfg.model_copy(update={"record_episodes": True})
        self.core = BatchedRoutingCore(scene, pipe, 1, cfg, field=field)
        self.observation_space, self.action_space = make_spaces(self.core)
        self.render_mode = render_mode
        self._renderer: RouteRenderer | None = None
        self._finished: EpisodeResult | None = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._finished = None
        return self.core.reset(seed=seed)[0], {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.core.step(
            np.asarray(action, dtype=np.float32).reshape(1, ACT_DIM)
        )
        done = bool(info["done"][0])
        if done and self.render_mode is not None:
            self._finished = self.core.pop_episodes()[-1]
        out = info["final_obs"][0] if done else obs[0]
        return (
            out,
            float(reward[0]),
            bool(terminated[0]),
            bool(truncated[0]),
            {key: info[key][0].item() for key in INFO_KEYS},
        )

    def render(self) -> np.ndarray | None:
        """RGB image (H, W, 3) of the route so far (the finished route after a last step)."""
        if self.render_mode is None:
            gym.logger.warn("render() without render_mode; pass render_mode='rgb_array'")
            return None
        core = self.core
        if self._renderer is None:
            self._renderer = RouteRenderer(core.task, core.field)
        if self._finished is not None:
            path = self._finished.path
            return self._renderer(path.sample(RENDER_SPACING_MM).xyz,
                                  self._finished.lead_out_points(RENDER_SPACING_MM))  # fmt: skip
        t = int(core.t[0])
        if t == 0:
            return self._renderer(np.empty((0, 3)))
        frame = rotate_frame_about_tangent(core.task.start_frame, core.theta[0])
        _, xyz, *_ = integrate_profile(
            core.node_s[0, : t + 1], core.node_kappa[0, : t + 1], core.node_tau[0, : t + 1],
            core.task.start_position, frame, RENDER_SPACING_MM,
        )  # fmt: skip
        return self._renderer(xyz)


class FrenetRoutingVectorEnv(VectorEnv):
    """``num_envs`` routing episodes stepped by one call of the batched core (SAME_STEP)."""

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}  # noqa: RUF012

    def __init__(
        self,
        num_envs: int = 1,
        scene: Any = "aeroengine",
        pipe: str = "Pipe-1",
        config: EnvConfig | dict[str, Any] | str | Path | None = None,
        seed: int | None = None,
        *,
        field: Any = None,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None:
            raise ValueError("the vector env does not render; render a FrenetRoutingEnv")
        self.core = BatchedRoutingCore(scene, pipe, num_envs, as_config(config), seed, field=field)
        self.num_envs = self.core.num_envs
        self.single_observation_space, self.single_action_space = make_spaces(self.core)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None

    def reset(
        self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if isinstance(seed, list | tuple):
            seed = seed[0] if seed else None
        super().reset(seed=seed)
        return self.core.reset(seed=seed), {}

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.core.step(actions)
        done = info["done"]
        live = ~done
        infos: dict[str, Any] = {}
        for key in INFO_KEYS:
            infos[key] = np.where(live, info[key], np.zeros((), info[key].dtype))
            infos[f"_{key}"] = live
        if done.any():
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(done):
                final_obs[i] = info["final_obs"][i]
            final_info: dict[str, Any] = {}
            for key in INFO_KEYS:
                final_info[key] = np.where(done, info[key], np.zeros((), info[key].dtype))
                final_info[f"_{key}"] = done
            infos["final_obs"], infos["_final_obs"] = final_obs, done
            infos["final_info"], infos["_final_info"] = final_info, done.copy()
        return obs, reward, terminated, truncated, infos
