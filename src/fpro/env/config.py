"""Typed configuration of the routing environment (Section 3.3, Table 1).

Every weight, threshold and scale of the MDP lives here with the paper's value as the
default. The paper prints four objective weights ``[w1, w2, w3, w4] = [0.0875, 0.005,
2.5, 1]`` for the five terms of Eq. (26) without units (NOTES.md). The text calls
r_o "a weighted sum of four components", so fpro reads Table 1 as the weights of
``r_dist`` (per mm), ``r_angle`` (per degree), ``r_obs`` and ``r_manuf`` (fractions of
the segment's sample points, Eq. 30-31), and gives the fifth term, ``r_len`` (per mm,
Eq. 29), its own documented weight. docs/environment.md states each term's per-step
magnitude.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from fpro.errors import InputError


class RewardConfig(BaseModel):
    """Weights and thresholds of the stage-guided reward, Eq. (25)-(36)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    w_dist: float = Field(0.0875, ge=0, description="Eq. 27 weight, per mm of approach (w1)")
    w_angle: float = Field(0.005, ge=0, description="Eq. 28 weight, per degree of turn (w2)")
    w_len: float = Field(0.0175, ge=0, description="Eq. 29 weight, per mm of new pipe")
    w_obs: float = Field(2.5, ge=0, description="Eq. 30 weight, per colliding fraction (w3)")
    w_manuf: float = Field(1.0, ge=0, description="Eq. 31 weight, per violating fraction (w4)")
    r_fail: float = Field(
        0.0, ge=0, description="not in the paper: charged once when an episode ends in failure"
    )
    stage_bonus: bool = Field(True, description="False removes r_s of Eq. 35-36 (FPRO-R)")
    r_bonus: float = Field(10.0, ge=0, description="one-time bonus entering alignment/shooting")
    w_align: float = Field(20.0, ge=0, description="Eq. 35 weight of the l_align decrease")
    w_shoot: float = Field(50.0, ge=0, description="Eq. 36 weight of the l_align decrease")
    align_cap: float | None = Field(
        None,
        gt=0,
        description="not in the paper: l_align is capped here in r_align and the entering "
        "step pays w_align (cap - l_align), so the shaping no longer rewards entering the "
        "alignment ball misaligned; None is Eq. 35-36 as printed",
    )
    eps_align_mm: float = Field(200.0, gt=0, description="distance that starts alignment, mm")
    eps_shoot: float = Field(0.1, gt=0, description="l_align that starts shooting")
    eps_final: float = Field(0.05, gt=0, description="l_align that completes the route")

    @model_validator(mode="after")
    def _ordered(self) -> RewardConfig:
        if not self.eps_final < self.eps_shoot:
            raise ValueError(
                f"eps_final ({self.eps_final}) must be below eps_shoot ({self.eps_shoot})"
            )
        return self


class EnvConfig(BaseModel):
    """The routing MDP: action scaling (Eq. 23), sampling (Eq. 30-31), episode limits,
    observation scaling (Eq. 21-22) and the reward (Eq. 25-36).

    Lengths in mm. The kappa and tau ranges of the action come from the scene's
    manufacturing limits (Eq. 20), not from here.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    s_max_mm: float = Field(20.0, gt=0, description="largest segment length of one action")
    ds_min_mm: float = Field(
        1.0, gt=0, description="shortest segment: a = -1 maps here, keeping s_{t+1} > s_t"
    )
    n_samples: int = Field(20, ge=1, le=1000, description="N points per segment (Eq. 30-31)")
    max_steps: int = Field(64, ge=1, description="truncation horizon (Table 1)")
    integrator: Literal["magnus", "rk4"] = "magnus"
    terminate_on_collision: bool = Field(
        True, description="a segment touching an obstacle ends the episode as a failure"
    )
    ray_range_mm: float = Field(
        100.0, gt=0, description="range of the distance rays d_t (5 full segments ahead)"
    )
    obs_dist_scale_mm: float = Field(
        200.0, gt=0, description="r_tar - r is divided by this in the observation"
    )
    lead_out_spacing_mm: float = Field(
        1.0, gt=0, description="sample spacing of the straight lead-out's collision check"
    )
    record_episodes: bool = Field(
        False, description="keep every finished episode as an EpisodeResult (slower)"
    )
    reward: RewardConfig = RewardConfig()

    @model_validator(mode="after")
    def _ordered(self) -> EnvConfig:
        if not self.ds_min_mm < self.s_max_mm:
            raise ValueError(
                f"ds_min_mm ({self.ds_min_mm}) must be below s_max_mm ({self.s_max_mm})"
            )
        return self

    @classmethod
    def from_yaml(cls, path: str | Path) -> EnvConfig:
        """Load a YAML (or JSON) file; errors name the file, the field and the value."""
        path = Path(path)
        try:
            data = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
        except OSError as exc:
            raise InputError(f"cannot read: {exc.strerror}", file=path) from exc
        except yaml.YAMLError as exc:
            raise InputError(f"not valid YAML: {exc}", file=path) from exc
        return cls.from_dict(data, file=path)

    @classmethod
    def from_dict(cls, data: Any, *, file: str | Path | None = None) -> EnvConfig:
        """Validate a mapping; a bad field raises InputError naming it."""
        try:
            return cls.model_validate(data)
        except ValidationError as exc:
            err = exc.errors()[0]
            field = ".".join(str(p) for p in err["loc"]) or None
            value = err.get("input")
            raise InputError(err["msg"], file=file, field=field, value=value) from exc
