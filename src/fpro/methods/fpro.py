"""Frenet-method rows: a trained policy's deterministic episode as a ``MethodResult``.

Every method that routes in the Frenet framework (FPRO, FPRO-N, FPRO-R, SAC, TD3, PPG)
ends the same way (Section 4.3): the best policy seen during training routes the task once
with its mean action, the episode's pipe is measured raw (PL, CFI, MVR of Eq. 11, l_align
of Eq. 32, end errors; ``fpro.env.episode``), then the same exact port closure
(``fpro.refine.close_task``) is applied and measured separately.

The FPRO rows themselves are :class:`FproMethod`: ``fpro.agents.train`` with
``PPOConfig.for_algo`` at the bench's budget and seed.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from fpro.methods.result import MethodResult
from fpro.scene import Scene

#: The raw route's metric keys copied from the episode (``fpro.env.episode``).
RAW_KEYS = ("pl_mm", "cfi", "mvr_percent", "l_align", "end_position_error_mm",
            "end_angle_error_deg", "success", "steps", "return")  # fmt: skip
#: File of the refined (port-to-port) path beside a run's result.
REFINED_PATH_FILE = "refined_path.json"

ActFn = Callable[[np.ndarray], np.ndarray]


def episode_samples(episode: Any, spacing: float) -> tuple[np.ndarray, ...]:
    """(s, xyz, kappa, tau) of an episode's pipe at ``spacing``, its straight lead-out
    (kappa = tau = 0) appended."""
    smp = episode.path.sample(spacing)
    lead = episode.lead_out_points(spacing)
    m = len(lead)
    s_lead = smp.s[-1] + episode.lead_out_mm * np.arange(1, m + 1) / max(m, 1)
    return (
        np.concatenate([smp.s, s_lead]),
        np.concatenate([smp.xyz, lead]),
        np.concatenate([smp.kappa, np.zeros(m)]),
        np.concatenate([smp.tau, np.zeros(m)]),
    )


def frenet_result(
    method: str,
    scene: Scene,
    pipe: str,
    *,
    seed: int,
    steps: int,
    wall_s: float,
    act: ActFn,
    env_config: Any,
    out_dir: Path,
    progress_csv: Path | None,
    closure_config: Any = None,
    guide: Any = None,
) -> MethodResult:
    """Route ``pipe`` once with the deterministic ``act`` (obs (1, O) -> actions (1, 4)),
    measure the raw pipe, close it on the port (``fpro.refine``) and measure that too.
    ``guide``: the guide route the policy was trained with (its observation includes
    look-ahead points of it: docs/environment.md), None for methods trained without one.

    Writes the refined path to ``out_dir/refined_path.json``.
    """
    from fpro.agents.envs import routing_core_factory
    from fpro.env.episode import METRIC_SPACING_MM
    from fpro.refine import close_task

    core = routing_core_factory(scene, pipe, env_config, guide)(1, 0, True)
    (episode,) = core.rollout_paths(act, 1)
    raw = {key: episode.metrics[key] for key in RAW_KEYS if key in episode.metrics}
    s, xyz, kappa, tau = episode_samples(episode, METRIC_SPACING_MM)

    tick = time.perf_counter()
    manufacturing = scene.manufacturing
    closure = close_task(episode.path, scene.tasks[pipe], core.field, manufacturing.limits,
                         config=closure_config, machine=manufacturing.machine)  # fmt: skip
    refined = {**closure.metrics(), "message": closure.message,
               "wall_s": time.perf_counter() - tick}  # fmt: skip
    closure.path.save(Path(out_dir) / REFINED_PATH_FILE, spacing=None)
    return MethodResult(
        method=method, pipe=pipe, seed=seed, steps=steps, wall_s=wall_s, path=episode.path,
        xyz=xyz, s=s, kappa=kappa, tau=tau, metrics=raw, refined=refined,
        progress_csv=progress_csv,
    )  # fmt: skip


@dataclass(frozen=True)
class FproMethod:
    """The FPRO rows: ``fpro``, ``fpro-n`` (no noise injection), ``fpro-r`` (no stage bonus).

    ``overrides`` are passed to ``PPOConfig.for_algo`` (Table 1 defaults otherwise). A run
    folder holding an unfinished training checkpoint is resumed.
    """

    algo: str
    overrides: Mapping[str, Any] = field(default_factory=dict)

    def __call__(
        self, scene: Scene, pipe: str, seed: int, steps: int, out_dir: Path
    ) -> MethodResult:
        from fpro.agents import PPOConfig, load_policy, train
        from fpro.agents.envs import stored_guide
        from fpro.agents.run_files import CHECKPOINT_FILE, PROGRESS_FILE

        out_dir = Path(out_dir)
        config = PPOConfig.for_algo(self.algo, **{**self.overrides, "total_steps": steps,
                                                  "seed": seed})  # type: ignore[arg-type]
        resume = (out_dir / CHECKPOINT_FILE).is_file()
        result = train(scene, pipe, config, out_dir, resume=resume, progress=False)
        policy = load_policy(result.policy_file)
        env_config = policy.env_config
        return frenet_result(
            self.algo, scene, pipe, seed=seed, steps=result.steps, wall_s=result.wall_s,
            act=lambda obs: policy.act(obs, deterministic=True), env_config=env_config,
            out_dir=out_dir, progress_csv=out_dir / PROGRESS_FILE,
            guide=stored_guide(policy.identity),
        )  # fmt: skip


fpro = FproMethod("fpro")
fpro_n = FproMethod("fpro-n")
fpro_r = FproMethod("fpro-r")
