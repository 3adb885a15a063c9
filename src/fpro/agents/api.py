"""Entry points on the real routing environment (``fpro.env``): train and roll out."""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from fpro.agents.config import PPOConfig
from fpro.agents.envs import (
    guide_length,
    needs_guide,
    resolve_scene,
    routing_core_factory,
    stored_guide,
    task_horizon,
)
from fpro.agents.guide_cache import cached_guide_route
from fpro.agents.policy import Policy, identity_env_config, load_policy
from fpro.agents.progress import TrainProgress
from fpro.agents.run_files import METRICS_FILE
from fpro.agents.trainer import Callback, TrainResult, read_run, train_core
from fpro.errors import FproError
from fpro.io import atomic_write_json, json_safe

#: A horizon above LONG_HORIZON_STEPS with a budget below LONG_PIPE_STEPS earns a hint to
#: give the run more steps: E2-4 and E3-7 (322 and 309 steps, 388 and 405 updates in 4 M
#: steps) did not succeed at seed 0, both did with 10 M steps (docs/benchmarks.md, "The
#: longest pipe", "E3-1 and E3-7 with the long-pipe budget").
LONG_HORIZON_STEPS = 300
LONG_PIPE_STEPS = 10_000_000


def _env_config(env_config: Any, config: PPOConfig) -> Any:
    """``env_config`` (or the defaults) with the reward's stage bonus set (FPRO-R: False)."""
    from fpro.env.config import EnvConfig

    base = env_config if env_config is not None else EnvConfig()
    reward = base.reward.model_copy(update={"stage_bonus": config.stage_bonus})
    return base.model_copy(update={"reward": reward, "record_episodes": False})


def train(
    scene: Any,
    task_name: str,
    config: PPOConfig | None = None,
    out_dir: str | Path = "out/train",
    resume: bool = False,
    progress: bool = True,
    *,
    env_config: Any = None,
    callbacks: Sequence[Callback] = (),
    notify: Callable[[str], None] | None = None,
) -> TrainResult:
    """Train FPRO-PPO on task ``task_name`` of ``scene`` (a built-in name, file or Scene).

    ``config.stage_bonus`` overrides ``env_config.reward.stage_bonus``. Writes
    ``out_dir/{policy.pt, checkpoint.pt, progress.csv, metrics.json}``; ``resume``
    continues the run whose checkpoint is in ``out_dir`` (only ``total_steps`` may change;
    ``env_config`` defaults to the run's own). With ``reward.guide = route`` (the default)
    the guide route is built first (``fpro.agents.envs.guide_route``, kept on disk by
    ``fpro.agents.guide_cache`` and stored with the policy as ``guide_mm``); where neither a
    search pipe nor a free-space pipe closes, the run trains without one.
    ``notify`` hears the guide's length (or why there is none) and how ``total_steps`` is
    rounded up to whole updates, when it is.
    """
    config = config if config is not None else PPOConfig()
    stored = read_run(out_dir)[1] if resume else {}
    if resume and env_config is None:
        env_config = identity_env_config(stored)
    scene_obj, scene_id = resolve_scene(scene)
    env = _env_config(env_config, config)
    task_horizon(scene_obj, task_name, env)  # refuses an unknown task first
    identity = {
        "scene": scene_id,
        "task": task_name,
        "task_fingerprint": scene_obj.task_fingerprint(task_name),
        "env_config": env.model_dump(mode="json"),
    }
    guide = stored_guide(stored) if needs_guide(env) else None
    if needs_guide(env) and guide is None:
        tick = time.perf_counter()

        def searching() -> None:
            if notify is not None:
                notify(
                    f"searching for the guide route of {task_name}: the shortest closed "
                    "search or free-space pipe (minutes on a large scene; kept in the "
                    "field cache)"
                )

        try:
            guide, from_cache = cached_guide_route(scene_obj, task_name, before_search=searching)
        except FproError as exc:  # no search route closes: train on the approach potential
            env = env.model_copy(update={"reward": env.reward.model_copy(
                update={"guide": "none"})})  # fmt: skip
            identity["env_config"] = env.model_dump(mode="json")
            message = f"no guide route ({exc}); training with reward.guide = none"
        else:
            took = "from the cache" if from_cache else f"{time.perf_counter() - tick:.0f} s"
            message = (f"guide route: the closed search or free-space pipe, "
                       f"{guide_length(guide):.0f} mm ({took})")
        if notify is not None:
            notify(message)
    if guide is not None:
        identity["guide_mm"] = guide.tolist()
    horizon = task_horizon(scene_obj, task_name, env, guide)
    make_core = routing_core_factory(scene_obj, task_name, env, guide)
    requested = config.total_steps
    config = config.with_horizon(horizon)
    total = config.num_updates * config.batch_size
    if notify is not None and total != requested:
        notify(f"{requested:,} steps -> {total:,}: {config.num_updates:,} updates of "
               f"{config.batch_size:,} ({config.num_envs} episodes x {config.rollout_steps} "
               "steps, the task's horizon)")  # fmt: skip
    if notify is not None and horizon > LONG_HORIZON_STEPS and total < LONG_PIPE_STEPS:
        updates = f"{config.num_updates:,} update{'s' if config.num_updates != 1 else ''}"
        notify(f"a long pipe (horizon {horizon} steps): {updates} in this budget, where a "
               "100-step task gets 1,200 in 4,000,000 steps; if it ends short of the port, "
               f"give it more, e.g. --steps {LONG_PIPE_STEPS} (docs/training.md, 'Long pipes need "
               "more steps')")  # fmt: skip
    # On resume the bar jumps to the checkpoint's step count with the first update.
    with TrainProgress(total, enabled=progress) as bar:
        result = train_core(
            make_core, identity, config, out_dir, resume=resume, callbacks=[bar, *callbacks]
        )
    # Record the best policy's episode once for its full metrics (CFI, MVR, end errors).
    (episode,) = rollout_deterministic(load_policy(result.policy_file), scene_obj, task_name)
    metrics_file = Path(out_dir) / METRICS_FILE
    metrics = json.loads(metrics_file.read_text(encoding="utf-8"))
    metrics["best_episode"] = episode.metrics
    atomic_write_json(metrics_file, json_safe(metrics))
    return dataclasses.replace(result, best_episode=episode.metrics)


def rollout_deterministic(
    policy: Policy,
    scene: Any,
    task_name: str | None = None,
    n_episodes: int = 1,
    *,
    env_config: Any = None,
) -> list[Any]:
    """Route ``n_episodes`` episodes with clip(mu) and return their ``EpisodeResult`` s.

    The environment uses the policy's training env config unless ``env_config`` is given;
    ``task_name`` defaults to the policy's task.
    """

    task = task_name if task_name is not None else policy.identity.get("task")
    if task is None:
        raise FproError("the policy names no task; pass task_name")
    if env_config is None:
        env_config = policy.env_config
    scene_obj, _ = resolve_scene(scene)
    guide = stored_guide(policy.identity) if needs_guide(env_config) else None
    core = routing_core_factory(scene_obj, task, env_config, guide)(n_episodes, 0, True)
    if core.obs_dim != policy.obs_dim:
        raise FproError(
            f"the policy expects {policy.obs_dim} observations, task {task!r} of this scene "
            f"gives {core.obs_dim} (another ray layout?)"
        )
    return core.rollout_paths(lambda obs: policy.act(obs, deterministic=True), n_episodes)
