"""The sweep file of ``fpro sweep --config``: what to train, what to vary, what to optimise.

::

    scene: simple
    pipe: S-1
    trials: 20
    metric: eval_l_align       # a progress.csv column, reported at every evaluation
    direction: minimize
    base:                      # a fpro train --config document (ppo, env sections)
      ppo: {total_steps: 60000}
    space:                     # any PPOConfig / EnvConfig field, as fpro train --set names it
      learning_rate: {low: 1.0e-4, high: 1.0e-3, log: true}
      ppo.clip_coef: {low: 0.1, high: 0.3}
      num_envs: {low: 32, high: 128, step: 32}
      env.reward.w_goal: {choices: [0.5, 1.0, 2.0]}

Every dimension is checked at load time against the models (its bounds or choices set
through ``fpro.agents.run_config``), so an unknown or mistyped field is a one-line error
naming the sweep file and the key. docs/scale-out.md describes the rest.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from fpro.agents.run_config import SECTIONS, load_run_config
from fpro.agents.trainer import COLUMNS
from fpro.env.config import RewardConfig
from fpro.errors import InputError
from fpro.io import read_mapping, validated

#: Metrics in the reward's own units: not comparable across trials that change the reward.
RETURN_METRICS = ("mean_return", "eval_return")


class Dimension(BaseModel):
    """One searched setting: ``choices`` (categorical), or ``low``..``high`` (integers
    when both bounds are integers and no ``log`` float step is given; ``step`` for a grid,
    ``log`` for a log-uniform range)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    low: float | int | None = None
    high: float | int | None = None
    log: bool = False
    step: float | int | None = Field(None, gt=0)
    choices: list[Any] | None = Field(None, min_length=1)

    @model_validator(mode="after")
    def _check(self) -> Dimension:
        if self.choices is not None:
            if self.low is not None or self.high is not None:
                raise ValueError("give choices or low/high, not both")
            return self
        if self.low is None or self.high is None:
            raise ValueError("give low and high (or choices)")
        if self.low > self.high:
            raise ValueError("low must not exceed high")
        if self.log and self.low <= 0:
            raise ValueError("a log range needs low > 0")
        return self

    @property
    def is_int(self) -> bool:
        return (self.choices is None and isinstance(self.low, int)
                and isinstance(self.high, int)
                and (self.step is None or isinstance(self.step, int)))  # fmt: skip

    def corners(self) -> list[Any]:
        """The values whose validity stands for the whole dimension."""
        return list(self.choices) if self.choices is not None else [self.low, self.high]


class PrunerConfig(BaseModel):
    """Optuna's MedianPruner: prune a trial whose reported value is worse than the median
    of earlier trials at the same step, after ``startup_trials`` trials and from its
    ``warmup_evaluations``-th evaluation on."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    startup_trials: int = Field(5, ge=0)
    warmup_evaluations: int = Field(2, ge=0)
    enabled: bool = True


class SweepConfig(BaseModel):
    """A sweep: the task, the trial budget, the objective and the search space."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    scene: str = "simple"
    pipe: str
    trials: int = Field(20, gt=0)
    study: str | None = Field(None, description="study name (default: the file's stem)")
    storage: str | None = Field(None, description="Optuna storage URL (default: "
                                "sqlite:///OUT/study.db)")
    out: Path | None = Field(None, description="folder (default: out/sweep/STUDY)")
    metric: str = "eval_return"
    direction: Literal["maximize", "minimize"] = "maximize"
    seed: int = Field(0, ge=0, description="the TPE sampler's seed")
    base: dict[str, dict[str, Any]] = Field(default_factory=dict)
    space: dict[str, Dimension] = Field(min_length=1)
    pruner: PrunerConfig = PrunerConfig()
    heartbeat_s: int = Field(30, gt=0, description="a running trial's heartbeat; one silent "
                             "for 3 heartbeats (its process killed) is failed and retried")

    @model_validator(mode="after")
    def _check(self) -> SweepConfig:
        if self.metric not in COLUMNS:
            raise ValueError(f"metric {self.metric!r} is not a progress.csv column "
                             f"(e.g. eval_return, eval_success, eval_l_align)")
        unknown = sorted(set(self.base) - set(SECTIONS))
        if unknown:
            raise ValueError(f"base: unknown section {unknown[0]!r} (known: "
                             f"{', '.join(SECTIONS)})")
        return self


def assignment(key: str, value: Any) -> str:
    """``KEY=VALUE`` as ``fpro train --set`` reads it (VALUE as JSON, a YAML subset)."""
    return f"{key}={json.dumps(value)}"


def load_sweep(path: str | Path) -> SweepConfig:
    """The checked sweep file: the model, then every dimension's corners through the
    training config loader; errors name the file, the field and the value."""
    path = Path(path)
    sweep = validated(SweepConfig, read_mapping(path), file=path)
    try:
        load_run_config(None, (), base=sweep.base)
    except InputError as exc:
        raise InputError(exc.reason, file=path, field=f"base.{exc.field}",
                         value=exc.value) from None  # fmt: skip
    reward = [k for k in sweep.space
              if k.startswith("env.reward.") or k in RewardConfig.model_fields]
    if reward and sweep.metric in RETURN_METRICS:
        raise InputError(f"is measured in the reward that {reward[0]} changes, so trials "
                         "are not comparable; choose eval_success, eval_l_align or "
                         "eval_end_error_mm", file=path, field="metric", value=sweep.metric)
    for key, dim in sweep.space.items():
        for value in dim.corners():
            try:
                load_run_config(None, [assignment(key, value)], base=sweep.base)
            except InputError as exc:
                raise InputError(exc.reason, file=path, field=f"space.{key}",
                                 value=value) from None  # fmt: skip
    return sweep
