"""SAC and TD3 (Section 4.3) from Stable-Baselines3, unchanged, on fpro's routing MDP.

The algorithms are SB3's own; fpro only supplies the environment (``fpro.env.sb3``: the same
observation, action and reward as FPRO, same step budget and seed) and a callback that keeps
the best policy seen during training: every ``eval_interval`` environment steps the
deterministic policy routes the task once (``fpro.agents.rollout.evaluate``) and is ranked
like FPRO's trainer ranks its evaluations (success, then l_align, then PL). The kept policy
is then measured raw and after ``fpro.refine`` (``fpro.methods.fpro.frenet_result``).

Budget (stated, the same for both): ``n_envs`` rows are stepped together and each vector
step is followed by ``gradient_steps`` SGD steps, i.e. one gradient step of
``batch_size`` transitions per ``n_envs / gradient_steps`` = 64 environment steps by
default. SB3's default of one gradient step per environment step costs about 8 ms (SAC)
per step on one core, about 70 min per 500 k-step run; at 1/64 a run takes about 70 s
(SAC) and 51 s (TD3). What the ratio costs in route quality is measured against SB3's
default ratio in docs/benchmarks.md ("SAC and TD3: the update ratio").

Files in the run folder: ``best_model.zip`` (SB3 format, ``SAC.load``), ``progress.csv``
(steps, mean_return, evaluation and best columns), ``refined_path.json``.
"""

from __future__ import annotations

import copy
import io
import math
import time
from pathlib import Path
from typing import Any, Literal

import numpy as np
import torch
from pydantic import BaseModel, ConfigDict, Field
from stable_baselines3 import SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.noise import NormalActionNoise

from fpro.agents.rollout import derive_seed, evaluate, rank
from fpro.agents.run_files import PROGRESS_FILE
from fpro.agents.threads import torch_threads
from fpro.env.config import EnvConfig
from fpro.env.core import BatchedRoutingCore
from fpro.env.sb3 import SB3RoutingVecEnv, silent_logger
from fpro.io import atomic_write_bytes, atomic_write_text, csv_text
from fpro.methods.fpro import frenet_result
from fpro.methods.result import MethodResult
from fpro.scene import Scene

Algo = Literal["sac", "td3"]
BEST_MODEL_FILE = "best_model.zip"
#: Columns of progress.csv (names shared with fpro.agents.trainer.COLUMNS where they agree).
COLUMNS = ("steps", "wall_s", "episodes", "mean_return", "success_rate", "mean_l_align",
           "eval_return", "eval_success", "eval_l_align", "eval_pl_mm",
           "best_success", "best_l_align", "best_pl_mm")  # fmt: skip


class SB3Config(BaseModel):
    """Hyper-parameters of the SB3 runs; network, learning rate and gamma as Table 1."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    n_envs: int = Field(64, gt=0, description="rows of the batched core stepped together")
    net_arch: tuple[int, ...] = Field((128, 128), min_length=1, description="Table 1: 2 x 128")
    learning_rate: float = Field(3e-4, gt=0, description="Table 1")
    gamma: float = Field(0.95, gt=0, le=1, description="Table 1")
    batch_size: int = Field(256, gt=0, description="transitions per gradient step")
    buffer_size: int = Field(1_000_000, gt=0, description="replay buffer, transitions")
    learning_starts: int = Field(5_000, ge=0, description="environment steps before updates")
    train_freq: int = Field(1, gt=0, description="vector steps between updates")
    gradient_steps: int = Field(1, gt=0, description="gradient steps per update")
    tau: float = Field(0.005, gt=0, le=1, description="target network Polyak coefficient")
    ent_coef: str = Field(
        "auto_0.1", description="SAC entropy coefficient (SB3 syntax: auto tuned from 0.1)"
    )
    action_noise_std: float = Field(
        0.1, ge=0, description="TD3 exploration: Gaussian noise on the [-1, 1] action"
    )
    eval_interval: int = Field(10_000, gt=0, description="environment steps between evaluations")
    torch_threads: int = Field(1, gt=0, description="torch intra-op threads")


class _MeanAdapter:
    """``fpro.agents.rollout.evaluate``'s model interface over an SB3 policy: the
    deterministic action (SAC: tanh of the mean, TD3: the actor) stands for mu,
    observations are not normalised."""

    def __init__(self, model: BaseAlgorithm) -> None:
        self.model = model

    @staticmethod
    def normalizer(obs: torch.Tensor) -> torch.Tensor:
        return obs

    def mean(self, obs: torch.Tensor) -> torch.Tensor:
        action, _ = self.model.predict(obs.numpy(), deterministic=True)
        return torch.from_numpy(np.asarray(action, np.float32))


class BestPolicyCallback(BaseCallback):
    """Evaluate deterministically every ``interval`` steps, keep the best policy (ranked as
    FPRO's trainer), log progress rows; ``best_state`` holds the best policy's weights."""

    def __init__(self, eval_core: Any, interval: int, eval_seed: int, out_dir: Path) -> None:
        super().__init__()
        self.eval_core, self.interval, self.eval_seed = eval_core, interval, eval_seed
        self.out_dir = out_dir
        self.next_eval = interval
        self.best: dict[str, float] | None = None
        self.best_state: dict[str, torch.Tensor] | None = None
        self.rows: list[dict[str, float]] = []
        self._episodes: dict[str, list[float]] = {"r": [], "success": [], "l_align": []}
        self._start = time.perf_counter()

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:
            if "episode" in info:
                self._episodes["r"].append(info["episode"]["r"])
                self._episodes["success"].append(float(info["success"]))
                self._episodes["l_align"].append(info["l_align"])
        if self.num_timesteps >= self.next_eval:
            self.next_eval += self.interval
            self._evaluate()
        return True

    def _on_training_end(self) -> None:
        if not self.rows or self.rows[-1]["steps"] != self.num_timesteps:
            self._evaluate()

    def _evaluate(self) -> None:
        evaluation = evaluate(self.eval_core, _MeanAdapter(self.model), self.eval_seed)
        if self.best is None or rank(evaluation) < rank(self.best):
            self.best = {**evaluation, "steps": float(self.num_timesteps)}
            self.best_state = copy.deepcopy(self.model.policy.state_dict())
            buffer = io.BytesIO()
            self.model.save(buffer)
            atomic_write_bytes(self.out_dir / BEST_MODEL_FILE, buffer.getvalue())
        eps = self._episodes

        def mean(key: str) -> float:
            return float(np.mean(eps[key])) if eps[key] else math.nan

        best = self.best
        self.rows.append({
            "steps": float(self.num_timesteps), "wall_s": time.perf_counter() - self._start,
            "episodes": float(len(eps["r"])), "mean_return": mean("r"),
            "success_rate": mean("success"), "mean_l_align": mean("l_align"),
            "eval_return": evaluation["return"], "eval_success": evaluation["success"],
            "eval_l_align": evaluation["l_align"], "eval_pl_mm": evaluation["pl_mm"],
            "best_success": best["success"], "best_l_align": best["l_align"],
            "best_pl_mm": best["pl_mm"],
        })  # fmt: skip
        self._episodes = {key: [] for key in eps}
        atomic_write_text(self.out_dir / PROGRESS_FILE, csv_text(self.rows, COLUMNS))


def _build(
    algo: Algo, env: SB3RoutingVecEnv, config: SB3Config, seed: int, steps: int
) -> BaseAlgorithm:
    """SB3's SAC or TD3 with ``config`` (everything else SB3's defaults). The replay buffer
    is capped at the run's transitions: it never wraps either way, and is allocated up front."""
    buffer = min(config.buffer_size, max(steps + config.n_envs, config.batch_size))
    common = dict(
        policy="MlpPolicy", env=env, learning_rate=config.learning_rate,
        buffer_size=buffer, learning_starts=config.learning_starts,
        batch_size=config.batch_size, tau=config.tau, gamma=config.gamma,
        train_freq=config.train_freq, gradient_steps=config.gradient_steps,
        policy_kwargs={"net_arch": list(config.net_arch)}, seed=seed, device="cpu", verbose=0,
    )  # fmt: skip
    if algo == "sac":
        return SAC(**common, ent_coef=config.ent_coef)
    noise = NormalActionNoise(np.zeros(4), np.full(4, config.action_noise_std))
    return TD3(**common, action_noise=noise)


class SB3Method:
    """A ``MethodFn`` training SB3's ``algo`` ("sac" or "td3") with ``config``."""

    def __init__(self, algo: Algo, config: SB3Config | None = None) -> None:
        if algo not in ("sac", "td3"):
            raise ValueError(f"unknown SB3 algorithm {algo!r}")
        self.algo = algo
        self.config = config if config is not None else SB3Config()

    def __call__(
        self, scene: Scene, pipe: str, seed: int, steps: int, out_dir: Path
    ) -> MethodResult:
        config, out_dir = self.config, Path(out_dir)
        env_config = EnvConfig()
        train_env = SB3RoutingVecEnv(scene, pipe, config.n_envs, config=env_config,
                                     seed=derive_seed(seed, 0))  # fmt: skip
        field = train_env.core.field
        eval_core = BatchedRoutingCore(scene, pipe, 1, config=env_config, field=field)
        callback = BestPolicyCallback(eval_core, config.eval_interval, derive_seed(seed, 4),
                                      out_dir)  # fmt: skip
        with torch_threads(config.torch_threads):
            model = _build(self.algo, train_env, config, seed, steps)
            model.set_logger(silent_logger())
            tick = time.perf_counter()
            model.learn(steps, callback=callback)
            wall_s = time.perf_counter() - tick
            assert callback.best_state is not None, "training ends with an evaluation"
            model.policy.load_state_dict(callback.best_state)
            return frenet_result(
                self.algo, scene, pipe, seed=seed, steps=int(model.num_timesteps),
                wall_s=wall_s, act=lambda obs: model.predict(obs, deterministic=True)[0],
                env_config=env_config, out_dir=out_dir, progress_csv=out_dir / PROGRESS_FILE,
            )  # fmt: skip


sac = SB3Method("sac")
td3 = SB3Method("td3")
