"""Where the trainer's rollouts come from: collected in line before each update, or by a
second process while the previous update runs (``PPOConfig.async_rollout``).

In line, rollout u is collected with the policy after update u - 1 (on-policy PPO). The
worker collects rollout u + 1 while update u runs, so that rollout's behaviour policy is the
one before update u: a policy lag of one update, which PPO's ratio to the stored behaviour
log-probabilities accounts for (the clipped surrogate was written for that ratio). On two
cores the update and the rollout then overlap (docs/training.md, "A second process for the
rollouts"). Both are deterministic for a seed; a checkpoint holds the behaviour policy of
the rollout in flight, so a resumed run repeats the uninterrupted one.
"""

from __future__ import annotations

import multiprocessing
import signal
import sys
import traceback
from multiprocessing.connection import Connection
from typing import Any

import torch

from fpro.agents.config import PPOConfig
from fpro.agents.envs import BatchedCore
from fpro.agents.policy import ActorCritic
from fpro.agents.returns import ReturnScaler
from fpro.agents.rollout import Rollout, collect_rollout, derive_seed
from fpro.agents.threads import torch_threads


def _seeds(config: PPOConfig, update: int) -> tuple[int, int]:
    """The action-draw generator's and the environment's seed of rollout ``update``."""
    return derive_seed(config.seed, 2, update), derive_seed(config.seed, 3, update)


class InlineRollouts:
    """Rollout u collected in this process with the current policy, just before update u;
    the update's minibatch order continues the rollout's random stream (``gen``)."""

    def __init__(self, core: BatchedCore, model: ActorCritic, config: PPOConfig,
                 scaler: ReturnScaler | None) -> None:  # fmt: skip
        self._core, self._model, self._config, self._scaler = core, model, config, scaler

    def next(self, update: int, gen: torch.Generator) -> Rollout:
        """Rollout ``update``, collected now with the current policy."""
        draw_seed, env_seed = _seeds(self._config, update)
        gen.manual_seed(draw_seed)
        return collect_rollout(self._core, self._model, self._config, gen, env_seed,
                               self._scaler)  # fmt: skip

    def behaviour_state(self) -> dict[str, torch.Tensor] | None:
        """The policy of a rollout in flight: none in line."""
        return None

    def close(self) -> None:
        """Nothing runs beside this process."""


class WorkerRollouts:
    """Rollouts collected by a forked worker process, one update ahead of the trainer.

    ``behaviour`` is the policy of the first rollout (``first_update``): the stored one on
    resume, else the current model. ``scaler`` (the return scaler, or None) is the state
    before that rollout; after each :meth:`next` it holds the state after the rollout
    returned, which is what a checkpoint stores.
    """

    def __init__(self, core: BatchedCore, model: ActorCritic, config: PPOConfig,
                 scaler: ReturnScaler | None, first_update: int, num_updates: int,
                 behaviour: dict[str, torch.Tensor] | None = None) -> None:  # fmt: skip
        self._model, self._config, self._scaler = model, config, scaler
        self._num_updates = num_updates
        self._behaviour = _cloned(model.state_dict() if behaviour is None else behaviour)
        context = multiprocessing.get_context("fork")
        self._conn, child = context.Pipe()
        self._process = context.Process(
            target=_serve, args=(child, self._conn, core, model, config, scaler),
            name="fpro-rollouts", daemon=True,
        )  # fmt: skip
        self._process.start()
        child.close()
        self._pending: int | None = None
        if first_update < num_updates:
            self._submit(first_update)

    def _submit(self, update: int) -> None:
        self._conn.send((update, self._behaviour))
        self._pending = update

    def next(self, update: int, gen: torch.Generator) -> Rollout:
        """Rollout ``update`` (waiting for the worker), after sending it the current policy
        for rollout ``update + 1``; ``gen`` is reseeded for this update's minibatch order."""
        if self._pending != update:
            raise RuntimeError(f"rollout {update} asked for, {self._pending} in flight")
        try:
            kind, payload = self._conn.recv()
        except EOFError as exc:
            raise RuntimeError(
                f"the rollout worker ended without an answer (exit code "
                f"{self._process.exitcode})"
            ) from exc
        if kind == "error":
            raise RuntimeError(f"the rollout worker failed:\n{payload}")
        rollout, scaler_state = payload
        if self._scaler is not None:
            self._scaler.load_state_dict(scaler_state)
        self._pending = None
        # the next rollout runs with the policy before this update: the one-update lag
        self._behaviour = _cloned(self._model.state_dict())
        if update + 1 < self._num_updates:
            self._submit(update + 1)
        gen.manual_seed(derive_seed(self._config.seed, 5, update))  # the minibatch order
        return rollout

    def behaviour_state(self) -> dict[str, torch.Tensor] | None:
        """The policy of the rollout in flight (stored in checkpoints for an exact resume)."""
        return self._behaviour

    def close(self) -> None:
        """Stop the worker: told to when idle, killed when a rollout is in flight (nothing
        of it is kept; it ignores SIGTERM, see :func:`_serve`)."""
        if self._process.is_alive() and self._pending is None:
            try:
                self._conn.send(None)
            except (BrokenPipeError, OSError):
                pass
            self._process.join(timeout=5.0)
        if self._process.is_alive():
            self._process.kill()
            self._process.join()
        self._conn.close()


def _cloned(state: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    return {key: value.detach().clone() for key, value in state.items()}


def _serve(conn: Connection, trainer_end: Connection, core: BatchedCore, model: ActorCritic,
           config: PPOConfig, scaler: ReturnScaler | None) -> None:  # fmt: skip
    """The worker's loop: (update, policy) in, (rollout, return-scaler state) out.

    The trainer handles Ctrl-C and SIGTERM (a signal to the process group reaches both),
    so the worker ignores them; it ends when told, when killed, or when the trainer's end
    of the pipe closes (the trainer died), for which it drops its inherited copy first.
    """
    trainer_end.close()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    gen = torch.Generator()
    with torch_threads(config.torch_threads):
        while True:
            try:
                job = conn.recv()
            except EOFError:
                break
            if job is None:
                break
            update, state = job
            try:
                model.load_state_dict(state)
                draw_seed, env_seed = _seeds(config, update)
                gen.manual_seed(draw_seed)
                rollout = collect_rollout(core, model, config, gen, env_seed, scaler)
                answer: tuple[str, Any] = ("ok", (rollout, _scaler_state(scaler)))
            except Exception:
                answer = ("error", traceback.format_exc())
            conn.send(answer)
            if answer[0] == "error":
                break
    conn.close()


def _scaler_state(scaler: ReturnScaler | None) -> dict[str, float] | None:
    return None if scaler is None else scaler.state_dict()


def can_fork() -> bool:
    """Whether a worker process may be forked here (Linux; fork is unsafe on macOS)."""
    return sys.platform.startswith("linux")
