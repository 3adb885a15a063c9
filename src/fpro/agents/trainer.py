"""The FPRO-PPO training loop: rollouts (``fpro.agents.rollout``), updates
(``fpro.agents.ppo``), best-policy evaluation, logs, checkpoints.

Each update is self-contained: the environment is reset with a seed derived from
``(config.seed, update)`` and the torch generator for actions, injected noise and minibatch
order is reseeded the same way; with ``rollout_steps`` = the episode horizon (the default)
every row's first episode runs to its natural end, later ones (after an early termination)
are cut at the window's end and bootstrapped with V. The model, optimiser, observation and
return statistics, step count, best evaluation and log rows are the whole state, so a
resumed run
repeats an uninterrupted one exactly (same seed, same CPU thread count) and loses at most
the updates since the last checkpoint. With ``async_rollout`` a worker process collects
each rollout one update ahead (``fpro.agents.collectors``); its behaviour policy is part
of the checkpoint.

Files in ``out_dir``: ``checkpoint.pt`` (every ``checkpoint_interval`` updates and at the
end), ``policy.pt`` (the best deterministic policy so far, ranked by success rate, then
end error, then PL; ``rank``), ``progress.csv`` (one row per update), ``metrics.json``
(at the end), and
``tb/`` TensorBoard logs when the ``tensorboard`` package is installed. All atomic.
"""

from __future__ import annotations

import contextlib
import csv
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from fpro.agents.checkpoint import (
    CHECKPOINT_FORMAT,
    POLICY_FORMAT,
    load_torch_file,
    save_torch_file,
)
from fpro.agents.collectors import InlineRollouts, WorkerRollouts, can_fork
from fpro.agents.config import PPOConfig
from fpro.agents.envs import BatchedCore, CoreFactory
from fpro.agents.interrupt import TrainingInterrupted, stop_on_signals
from fpro.agents.policy import ActorCritic
from fpro.agents.ppo import make_optimizer, ppo_update
from fpro.agents.returns import ReturnScaler
from fpro.agents.rollout import derive_seed, evaluate, rank
from fpro.agents.run_files import CHECKPOINT_FILE, METRICS_FILE, POLICY_FILE, PROGRESS_FILE
from fpro.agents.tensorboard import TensorBoardLog
from fpro.agents.threads import torch_threads
from fpro.errors import FproError
from fpro.io import atomic_write_json, atomic_write_text, csv_text, json_safe, remove_stale_temps

#: Columns of progress.csv, one row per update.
COLUMNS: tuple[str, ...] = (
    "update", "steps", "wall_s", "steps_per_s", "lr",
    "episodes", "mean_return", "mean_length", "success_rate", "mean_l_align", "max_stage",
    "eval_return", "eval_success", "eval_l_align", "eval_end_angle_deg", "eval_end_error_mm",
    "eval_pl_mm", "eval_stage",
    "best_success", "best_l_align", "best_end_angle_deg", "best_end_error_mm", "best_pl_mm",
    "policy_loss", "value_loss", "entropy", "approx_kl", "clip_frac", "explained_var",
    "log_std",
)  # fmt: skip

Callback = Callable[[dict[str, float]], None]


@dataclass(frozen=True)
class TrainResult:
    """What a finished :func:`train` run produced."""

    out_dir: Path
    policy_file: Path
    steps: int
    updates: int
    wall_s: float
    steps_per_s: float
    best: dict[str, float]
    resumed_from_update: int | None
    #: full metrics of the best policy's recorded episode (PL, CFI, MVR, end errors, ...)
    best_episode: dict[str, Any] | None = None


def policy_payload(model: ActorCritic, config: PPOConfig, identity: dict[str, Any]) -> dict:
    """The content of ``policy.pt``: weights, config, observation statistics, identity."""
    return {
        "model": {k: v.clone() for k, v in model.state_dict().items()},
        "obs_dim": model.obs_dim,
        "act_dim": model.act_dim,
        "config": config.model_dump(mode="json"),
        "identity": identity,
    }


def _check_identity(stored: dict[str, Any], identity: dict[str, Any], path: Path) -> None:
    for key, value in identity.items():
        if stored.get(key) != value:
            raise FproError(
                f"{path}: was trained with {key} = {stored.get(key)!r}, not {value!r}; "
                "use another --out folder or the original settings"
            )


def _resume_config(stored: PPOConfig, requested: PPOConfig, path: Path) -> PPOConfig:
    """The stored config; only ``total_steps`` may change on resume."""
    old, new = stored.model_dump(), requested.model_dump()
    if new["rollout_steps"] is None:  # the stored run has it resolved from the task
        new["rollout_steps"] = old["rollout_steps"]
    differ = [k for k in new if k != "total_steps" and old[k] != new[k]]
    if differ:
        raise FproError(
            f"{path}: cannot resume with changed settings {', '.join(differ)} "
            f"(the run used {', '.join(f'{k}={old[k]!r}' for k in differ)})"
        )
    return stored.model_copy(update={"total_steps": requested.total_steps})


def read_run(out_dir: str | Path) -> tuple[PPOConfig, dict[str, Any]]:
    """The :class:`PPOConfig` and identity of the run checkpointed in ``out_dir`` (resume)."""
    data = load_torch_file(Path(out_dir) / CHECKPOINT_FILE, CHECKPOINT_FORMAT)
    return PPOConfig.model_validate(data["config"]), dict(data["identity"])


def train_core(
    make_core: CoreFactory,
    identity: dict[str, Any],
    config: PPOConfig,
    out_dir: str | Path,
    *,
    resume: bool = False,
    callbacks: Sequence[Callback] = (),
) -> TrainResult:
    """Train on any batched core built by ``make_core`` (see :func:`fpro.agents.train`).

    ``identity`` (JSON-like: scene, task, env config) is stored in every file and checked on
    resume. ``callbacks`` receive each progress row (the progress bar is one).
    """
    out_dir = Path(out_dir)
    ckpt_path = out_dir / CHECKPOINT_FILE
    if resume and not ckpt_path.is_file():
        raise FproError(f"{out_dir}: nothing to resume (no {CHECKPOINT_FILE})")
    if not resume and ckpt_path.exists():
        raise FproError(f"{out_dir}: holds a training run already; pass --resume or a new --out")

    # temporary files of a run killed while writing (SIGKILL leaves them behind)
    remove_stale_temps(out_dir, (CHECKPOINT_FILE, POLICY_FILE, PROGRESS_FILE, METRICS_FILE))
    stored = load_torch_file(ckpt_path, CHECKPOINT_FORMAT) if resume else None
    if stored is not None:
        _check_identity(stored["identity"], identity, ckpt_path)
        config = _resume_config(PPOConfig.model_validate(stored["config"]), config, ckpt_path)

    with torch_threads(config.torch_threads):
        return _run(make_core, identity, config, out_dir, stored, callbacks)


def _run(
    make_core: CoreFactory,
    identity: dict[str, Any],
    config: PPOConfig,
    out_dir: Path,
    stored: dict[str, Any] | None,
    callbacks: Sequence[Callback],
) -> TrainResult:
    torch.manual_seed(config.seed)
    core = make_core(config.num_envs, derive_seed(config.seed, 0), False)
    config = config.with_horizon(getattr(core, "max_steps", 64))
    eval_core = make_core(config.eval_episodes, derive_seed(config.seed, 1), False)
    if core.act_dim != 4:
        raise FproError(f"the environment's action size is {core.act_dim}, FPRO needs 4")
    model = ActorCritic(
        core.obs_dim, core.act_dim, config.hidden_sizes, config.init_log_std, config.norm_obs,
        config.critic_hidden_sizes,
    )
    optimizer = make_optimizer(model, config.learning_rate)
    rows: list[dict[str, float]] = []
    best: dict[str, float] | None = None
    scaler = ReturnScaler() if config.norm_reward else None
    start_update, wall_before = 0, 0.0
    if stored is not None:
        model.load_state_dict(stored["model"])
        if scaler is not None:
            scaler.load_state_dict(stored["return_scaler"])
        optimizer.load_state_dict(stored["optimizer"])
        rows = [dict(r) for r in stored["rows"]]
        best = None if stored["best"] is None else dict(stored["best"])
        start_update, wall_before = int(stored["update"]), float(stored["wall_s"])

    gen = torch.Generator()
    # on resume, drop TensorBoard events logged after the checkpoint
    board = TensorBoardLog(out_dir / "tb",
                           purge_step=int(rows[-1]["steps"]) + 1 if rows else None)
    session_start = time.perf_counter()
    num_updates = config.num_updates
    update = start_update
    with contextlib.ExitStack() as stack:
        stop = stack.enter_context(stop_on_signals())
        stack.callback(board.close)
        rollouts = _rollouts(core, model, config, scaler, start_update, stored)
        stack.callback(rollouts.close)
        # the rows kept so far (a resumed run's, up to its checkpoint), then one line per
        # update appended: rewriting the whole file each update grew quadratically
        atomic_write_text(out_dir / PROGRESS_FILE, csv_text(rows, COLUMNS))
        progress = stack.enter_context(
            open(out_dir / PROGRESS_FILE, "a", encoding="utf-8", newline="")
        )
        progress_rows = csv.DictWriter(progress, fieldnames=COLUMNS, lineterminator="\n")
        for update in range(start_update, num_updates):
            tick = time.perf_counter()
            lr = config.learning_rate
            if config.anneal_lr:
                lr *= 1.0 - update / num_updates
            for group in optimizer.param_groups:
                group["lr"] = lr
            rollout = rollouts.next(update, gen)
            model.normalizer.update(torch.from_numpy(rollout.raw_obs))
            with torch_threads(config.update_threads or config.torch_threads):
                losses = ppo_update(model, optimizer, rollout.batch, config, gen)

            last = update == num_updates - 1
            evaluation = None
            if (update + 1) % config.eval_interval == 0 or last:
                evaluation = evaluate(eval_core, model, derive_seed(config.seed, 4))
                if best is None or rank(evaluation) < rank(best):
                    best = {**evaluation, "update": update + 1,
                            "steps": (update + 1) * config.batch_size}  # fmt: skip
                    payload = policy_payload(model, config, identity)
                    save_torch_file(out_dir / POLICY_FILE, POLICY_FORMAT, payload)

            elapsed = time.perf_counter() - tick
            row = _row(update, config, wall_before + time.perf_counter() - session_start,
                       elapsed, lr, rollout.episodes, evaluation, best, losses)  # fmt: skip
            rows.append(row)
            progress_rows.writerow(row)
            progress.flush()
            board.log(row)
            due = (update + 1) % config.checkpoint_interval == 0 or last
            if due:
                _save_checkpoint(out_dir, model, optimizer, config, identity, rows, best, row,
                                 scaler, rollouts.behaviour_state())  # fmt: skip
            for callback in callbacks:
                callback(row)
            if stop and not last:  # a signal came: keep this update, then stop
                if not due:
                    _save_checkpoint(out_dir, model, optimizer, config, identity, rows, best,
                                     row, scaler, rollouts.behaviour_state())  # fmt: skip
                raise TrainingInterrupted(out_dir, update + 1, int(row["steps"]))

    assert best is not None, "the last update always evaluates"
    wall_s = rows[-1]["wall_s"]
    steps = int(rows[-1]["steps"])
    atomic_write_json(
        out_dir / METRICS_FILE,
        json_safe(
            {
                "identity": identity,
                "algo": config.algo,
                "steps": steps,
                "updates": len(rows),
                "wall_s": wall_s,
                "steps_per_s": steps / wall_s if wall_s > 0 else None,
                "best": best,
                "config": config.model_dump(mode="json"),
            }
        ),
    )
    return TrainResult(
        out_dir=out_dir,
        policy_file=out_dir / POLICY_FILE,
        steps=steps,
        updates=len(rows),
        wall_s=wall_s,
        steps_per_s=steps / wall_s if wall_s > 0 else math.inf,
        best=best,
        resumed_from_update=None if stored is None else start_update,
    )


def _rollouts(
    core: BatchedCore,
    model: ActorCritic,
    config: PPOConfig,
    scaler: ReturnScaler | None,
    start_update: int,
    stored: dict[str, Any] | None,
) -> InlineRollouts | WorkerRollouts:
    """The rollout source of ``config.async_rollout`` (in line where no process can be
    forked); on resume the worker starts with the stored policy of the rollout in flight."""
    if not (config.async_rollout and can_fork()):
        return InlineRollouts(core, model, config, scaler)
    behaviour = None if stored is None else stored.get("behaviour_model")
    return WorkerRollouts(core, model, config, scaler, start_update, config.num_updates,
                          behaviour)  # fmt: skip


def _row(
    update: int,
    config: PPOConfig,
    wall_s: float,
    elapsed: float,
    lr: float,
    episodes: dict[str, np.ndarray],
    evaluation: dict[str, float] | None,
    best: dict[str, float] | None,
    losses: dict[str, float],
) -> dict[str, float]:
    def mean(key: str) -> float:
        values = episodes[key]
        return float(values.mean()) if values.size else math.nan

    nan = math.nan
    ev = evaluation or {}
    bs = best or {}
    return {
        "update": update + 1,
        "steps": (update + 1) * config.batch_size,
        "wall_s": wall_s,
        "steps_per_s": config.batch_size / elapsed if elapsed > 0 else nan,
        "lr": lr,
        "episodes": float(episodes["episode_return"].size),
        "mean_return": mean("episode_return"),
        "mean_length": mean("episode_length"),
        "success_rate": mean("success"),
        "mean_l_align": mean("l_align"),
        "max_stage": float(episodes["stage"].max()) if episodes["stage"].size else nan,
        "eval_return": ev.get("return", nan),
        "eval_success": ev.get("success", nan),
        "eval_l_align": ev.get("l_align", nan),
        "eval_end_angle_deg": ev.get("end_angle_deg", nan),
        "eval_end_error_mm": ev.get("end_error_mm", nan),
        "eval_pl_mm": ev.get("pl_mm", nan),
        "eval_stage": ev.get("stage", nan),
        "best_success": bs.get("success", nan),
        "best_l_align": bs.get("l_align", nan),
        "best_end_angle_deg": bs.get("end_angle_deg", nan),
        "best_end_error_mm": bs.get("end_error_mm", nan),
        "best_pl_mm": bs.get("pl_mm", nan),
        **losses,
    }


def _save_checkpoint(
    out_dir: Path,
    model: ActorCritic,
    optimizer: torch.optim.Optimizer,
    config: PPOConfig,
    identity: dict[str, Any],
    rows: list[dict[str, float]],
    best: dict[str, float] | None,
    row: dict[str, float],
    scaler: ReturnScaler | None,
    behaviour: dict[str, torch.Tensor] | None,
) -> None:
    save_torch_file(
        out_dir / CHECKPOINT_FILE,
        CHECKPOINT_FORMAT,
        {
            "update": int(row["update"]),
            "wall_s": row["wall_s"],
            "model": model.state_dict(),
            "optimizer": optimizer.state_dict(),
            "config": config.model_dump(mode="json"),
            "identity": identity,
            "rows": rows,
            "best": best,
            "return_scaler": None if scaler is None else scaler.state_dict(),
            "behaviour_model": behaviour,
        },
    )
