"""A training run's settings from one file plus overrides: ``fpro train --config --set``.

The file is YAML (or JSON) with two optional sections, each validated by its model with
unknown keys refused::

    ppo:                 # fpro.agents.PPOConfig
      total_steps: 2000000
      noise_alpha: 0.05
    env:                 # fpro.env.EnvConfig
      goal_frame: local
      reward: {preset: paper}

An override ``KEY=VALUE`` names a field by its dotted path (``ppo.noise_alpha``,
``env.reward.w_goal``) or by its bare name when exactly one section has it
(``noise_alpha``, ``w_goal``, ``goal_frame``); VALUE is read as YAML (``0.05``, ``true``,
``[64, 64]``).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from fpro.agents.config import PPOConfig
from fpro.env.config import EnvConfig, RewardConfig
from fpro.errors import InputError
from fpro.io import read_mapping, validated

SECTIONS = ("ppo", "env")


def _read(path: Path) -> dict[str, Any]:
    data = read_mapping(path)
    unknown = sorted(set(data) - set(SECTIONS))
    if unknown:
        raise InputError(
            f"unknown section (known: {', '.join(SECTIONS)})", file=path, field=unknown[0]
        )
    return {k: dict(v or {}) for k, v in data.items()}


def _locate(key: str) -> list[str]:
    """The dotted paths a bare override key may mean."""
    found = []
    for section, model in (("ppo", PPOConfig), ("env", EnvConfig)):
        if key in model.model_fields:
            found.append(f"{section}.{key}")
    if key in RewardConfig.model_fields:
        found.append(f"env.reward.{key}")
    return found


def _apply(data: dict[str, Any], assignment: str) -> None:
    key, sep, text = assignment.partition("=")
    key = key.strip()
    if not sep or not key:
        raise InputError("must be KEY=VALUE", field="--set", value=assignment)
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        raise InputError("the value is not valid YAML", field="--set", value=assignment) from None
    if key.split(".")[0] in SECTIONS:
        path = key
    else:
        paths = _locate(key)
        if not paths:
            raise InputError("no such setting in ppo or env", field="--set", value=key)
        if len(paths) > 1:
            raise InputError(f"ambiguous, write one of {', '.join(paths)}", field="--set",
                             value=key)  # fmt: skip
        path = paths[0]
    *parents, leaf = path.split(".")
    node = data
    for name in parents:
        child = node.setdefault(name, {})
        if not isinstance(child, dict):
            raise InputError("is not a section", field="--set", value=name)
        node = child
    node[leaf] = value


def load_run_config(
    path: str | Path | None = None,
    overrides: Sequence[str] = (),
    base: dict[str, dict[str, Any]] | None = None,
) -> tuple[PPOConfig, EnvConfig]:
    """(PPOConfig, EnvConfig) from ``base`` (e.g. a resumed run's), the file and the
    overrides, in that order; errors name the file, the field and the value."""
    data: dict[str, Any] = {k: dict(v) for k, v in (base or {}).items()}
    if path is not None:
        for section, values in _read(Path(path)).items():
            data[section] = _merge(data.get(section, {}), values)
    for assignment in overrides:
        _apply(data, assignment)
    where = None if path is None else str(path)
    ppo = validated(PPOConfig, data.get("ppo", {}), file=where, prefix=("ppo",))
    env = validated(EnvConfig, data.get("env", {}), file=where, prefix=("env",))
    return ppo, env


def _merge(old: dict[str, Any], new: dict[str, Any]) -> dict[str, Any]:
    out = dict(old)
    for key, value in new.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out
