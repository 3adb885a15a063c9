"""SLPR and m-SLPR as comparison methods (``MethodFn``, ``fpro.methods.registry``).

``fpro.methods.registry`` registers them as ``slpr`` and ``m-slpr``.

Each trains plain PPO (``fpro.agents.trainer.train_core``: the FPRO trainer without the
noise injection of Section 3.3.2, FPRO's own contribution) on
:class:`~fpro.methods.cartesian.core.SplineRoutingCore`, keeps the best deterministic
policy during training, routes once with it and measures the final curve at 1 mm
(``fpro.env.metrics``).

The best policy: the trainer's own rule (success, then l_align, then PL) suits FPRO,
whose routes are manufacturable by construction, but would ignore the penalties these
routers learn under (every NURBS route closes exactly, l_align = 0, so it would keep the
shortest collision-free curve whatever its MVR). Here the trainer checkpoints every update
and a callback keeps the model with the best deterministic evaluation by (success, then
return): ``best_policy.pt``. The trainer's evaluation is the same single deterministic
episode as the final route, so the kept return is the route's.

Files in ``out_dir``: the trainer's ``policy.pt``, ``checkpoint.pt``, ``progress.csv`` and
``metrics.json``; ``best_policy.pt`` and ``best.json`` (its update and score); and
``route.json`` (the curve's control points, weights, knots and metrics). An interrupted
run resumes from its checkpoint.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fpro.agents.checkpoint import (
    CHECKPOINT_FORMAT,
    POLICY_FORMAT,
    load_torch_file,
    save_torch_file,
)
from fpro.agents.config import PPOConfig
from fpro.agents.envs import resolve_scene
from fpro.agents.policy import load_policy
from fpro.agents.run_files import CHECKPOINT_FILE, PROGRESS_FILE
from fpro.agents.trainer import train_core
from fpro.env.metrics import centreline_metrics
from fpro.io import atomic_write_json, json_safe
from fpro.methods.cartesian.config import SplineRouterConfig
from fpro.methods.cartesian.core import SplineRoutingCore
from fpro.methods.cartesian.nurbs import CurveSamples, NurbsCurve
from fpro.methods.result import MethodResult
from fpro.scene import load_field

ROUTE_FILE = "route.json"
BEST_POLICY_FILE = "best_policy.pt"
BEST_FILE = "best.json"
#: Batching of the spline routers' PPO: 64 rows x 4 episodes of n_free steps per update,
#: minibatches of 512, 10 epochs (on ``simple`` S-1 every seed tried routed collision-free
#: within 30k steps; see tests/methods/test_cartesian_train.py).
ROWS, EPISODES_PER_UPDATE, MINIBATCH, EPOCHS = 64, 4, 512, 10


@dataclass(frozen=True)
class RouterRun:
    """A trained router's route: the curve, its 1 mm samples and metrics, steps trained."""

    curve: NurbsCurve
    samples: CurveSamples
    metrics: dict[str, Any]
    steps: int


def spline_ppo_config(steps: int, seed: int, n_free: int, **overrides: Any) -> PPOConfig:
    """Plain PPO (no noise injection) sized for episodes of ``n_free`` steps, evaluated and
    checkpointed every update (the best-policy callback reads the checkpoint)."""
    base: dict[str, Any] = {
        "total_steps": int(steps), "seed": int(seed), "num_envs": ROWS,
        "rollout_steps": EPISODES_PER_UPDATE * n_free, "minibatch_size": MINIBATCH,
        "update_epochs": EPOCHS, "noise_injection": False, "stage_bonus": False,
        "eval_interval": 1, "eval_episodes": 1, "checkpoint_interval": 1,
    }  # fmt: skip
    return PPOConfig(**{**base, **overrides})


class KeepBestByReturn:
    """Training callback: after each update, if its deterministic evaluation beats the best
    so far by (success, return), copy the model just checkpointed to ``best_policy.pt``."""

    def __init__(self, out_dir: Path) -> None:
        self.out_dir = out_dir
        file = out_dir / BEST_FILE
        self.best = json.loads(file.read_text(encoding="utf-8")) if file.is_file() else None

    @staticmethod
    def _score(success: float, ret: float) -> tuple[float, float]:
        return (0.0 if math.isnan(success) else success, -math.inf if math.isnan(ret) else ret)

    def __call__(self, row: dict[str, float]) -> None:
        score = self._score(row["eval_success"], row["eval_return"])
        if self.best is not None and score <= self._score(self.best["success"],
                                                          self.best["return"]):  # fmt: skip
            return
        ckpt = load_torch_file(self.out_dir / CHECKPOINT_FILE, CHECKPOINT_FORMAT)
        model = ckpt["model"]
        payload = {
            "model": model,
            "obs_dim": int(model["actor_mean.0.weight"].shape[1]),
            "act_dim": int(model["log_std"].shape[0]),
            "config": ckpt["config"],
            "identity": ckpt["identity"],
        }
        save_torch_file(self.out_dir / BEST_POLICY_FILE, POLICY_FORMAT, payload)
        self.best = {"update": int(row["update"]), "steps": int(row["steps"]),
                     "success": score[0], "return": score[1]}  # fmt: skip
        atomic_write_json(self.out_dir / BEST_FILE, self.best)


def train_router(
    scene: Any,
    pipe: str,
    router: SplineRouterConfig,
    ppo: PPOConfig,
    out_dir: str | Path,
    *,
    method: str,
) -> RouterRun:
    """Train, route once with the best deterministic policy and measure the curve."""
    out_dir = Path(out_dir)
    scene_obj, scene_id = resolve_scene(scene)
    field = load_field(scene_obj)

    def make_core(num_envs: int, seed: int, record: bool) -> SplineRoutingCore:
        config = router.model_copy(update={"record_episodes": record})
        return SplineRoutingCore(scene_obj, pipe, num_envs, config, seed, field=field)

    identity = {"scene": scene_id, "task": pipe, "method": method,
                "router_config": router.model_dump(mode="json")}  # fmt: skip
    resume = (out_dir / CHECKPOINT_FILE).is_file()
    keep = KeepBestByReturn(out_dir)
    result = train_core(make_core, identity, ppo, out_dir, resume=resume, callbacks=[keep])
    # no callback ran when a finished run is resumed without its best.json: the trainer's
    policy = load_policy(out_dir / BEST_POLICY_FILE if keep.best else result.policy_file)
    core = make_core(1, 0, True)
    (episode,) = core.rollout(lambda obs: policy.act(obs, deterministic=True), 1)
    curve = episode.curve
    samples = curve.sample(1.0)
    metrics = centreline_metrics(
        samples.s, samples.xyz, samples.tangent, samples.kappa, samples.tau, core.task, field,
        router.reward.s_ref_mm,
    )  # fmt: skip
    best_update = keep.best["update"] if keep.best else None
    metrics.update(**{"return": episode.episode_return, "best_update": best_update})
    atomic_write_json(out_dir / ROUTE_FILE, json_safe(
        {"method": method, "scene": scene_id, "pipe": pipe, "curve": curve.to_dict(),
         "metrics": metrics, "steps": result.steps}
    ))  # fmt: skip
    return RouterRun(curve, samples, metrics, result.steps)


def _run(
    method: str, router: SplineRouterConfig, scene: Any, pipe: str, seed: int, steps: int,
    out_dir: Path,
) -> MethodResult:  # fmt: skip
    tick = time.perf_counter()
    ppo = spline_ppo_config(steps, seed, router.n_free)
    run = train_router(scene, pipe, router, ppo, out_dir, method=method)
    samples = run.samples
    return MethodResult(
        method=method, pipe=pipe, seed=int(seed), steps=run.steps,
        wall_s=time.perf_counter() - tick, path=None, xyz=samples.xyz, s=samples.s,
        kappa=samples.kappa, tau=samples.tau, metrics=run.metrics, refined=None,
        progress_csv=Path(out_dir) / PROGRESS_FILE,
    )  # fmt: skip


def run_slpr(scene: Any, pipe: str, seed: int, steps: int, out_dir: Path) -> MethodResult:
    """SLPR (Section 4.2): cubic NURBS, maximum-curvature penalty, PPO for ``steps``."""
    return _run("slpr", SplineRouterConfig.slpr(), scene, pipe, seed, steps, out_dir)


def run_m_slpr(scene: Any, pipe: str, seed: int, steps: int, out_dir: Path) -> MethodResult:
    """m-SLPR (Section 4.2): quartic NURBS (C^3), Eq. 11 penalty, PPO for ``steps``."""
    return _run("m-slpr", SplineRouterConfig.m_slpr(), scene, pipe, seed, steps, out_dir)
