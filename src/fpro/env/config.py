"""Typed configuration of the routing environment (Section 3.3, Table 1).

Every weight, threshold and scale of the MDP lives here. The reward comes in two presets
(``RewardConfig.preset``): ``paper``, Eq. (25)-(36) as printed, kept for replication, and
``fpro`` (the default), a potential-based reward with a success bonus, a failure penalty
and an approach point set back behind the target port (docs/environment.md, "Reward
presets", gives the measured reason).

For the ``paper`` preset: the paper prints four objective weights
``[w1, w2, w3, w4] = [0.0875, 0.005, 2.5, 1]`` for the five terms of Eq. (26) without
units (docs/environment.md). The text calls r_o "a weighted sum of four components", so
fpro reads Table 1 as the weights of
``r_dist`` (per mm), ``r_angle`` (per degree), ``r_obs`` and ``r_manuf`` (fractions of
the segment's sample points, Eq. 30-31), and gives the fifth term, ``r_len`` (per mm,
Eq. 29), its own documented weight. docs/environment.md states each term's per-step
magnitude.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from fpro.io import read_mapping, validated

Preset = Literal["fpro", "paper"]

#: Defaults of the fields shared by both presets that differ between them.
PRESET_DEFAULTS: dict[str, dict[str, float]] = {
    "paper": {"w_len": 0.0175, "r_fail": 0.0},
    "fpro": {"w_len": 0.01, "r_fail": 10.0},
}


class RewardConfig(BaseModel):
    """Weights and thresholds of the reward: the ``paper`` preset (Eq. 25-36 as printed)
    or the ``fpro`` preset (potential-based, ``fpro.env.shaping``)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    preset: Preset = Field("fpro", description="fpro (default) or paper (Eq. 25-36 as printed)")

    # --- both presets ------------------------------------------------------------------
    w_len: float = Field(0.01, ge=0, description="Eq. 29 weight, per mm of new pipe")
    w_obs: float = Field(2.5, ge=0, description="Eq. 30 weight, per colliding fraction (w3)")
    w_manuf: float = Field(1.0, ge=0, description="Eq. 31 weight, per violating fraction (w4)")
    r_fail: float = Field(
        10.0, ge=0, description="charged once when an episode ends in failure (paper: 0)"
    )
    stage_bonus: bool = Field(
        True,
        description="False removes the stage-guided part (FPRO-R): r_s of Eq. 35-36 in the "
        "paper preset, the entry potential in the fpro preset",
    )
    eps_align_mm: float = Field(200.0, gt=0, description="distance that starts alignment, mm")
    eps_shoot: float = Field(0.1, gt=0, description="l_align that starts shooting")
    eps_final: float = Field(0.05, gt=0, description="l_align that completes the route")

    # --- paper preset only ---------------------------------------------------------------
    w_dist: float = Field(0.0875, ge=0, description="Eq. 27 weight, per mm of approach (w1)")
    w_angle: float = Field(0.005, ge=0, description="Eq. 28 weight, per degree of turn (w2)")
    r_bonus: float = Field(10.0, ge=0, description="one-time bonus entering alignment/shooting")
    w_align: float = Field(20.0, ge=0, description="Eq. 35 weight of the l_align decrease")
    w_shoot: float = Field(50.0, ge=0, description="Eq. 36 weight of the l_align decrease")
    align_cap: float | None = Field(
        None,
        gt=0,
        description="l_align is capped here in r_align and the entering step pays "
        "w_align (cap - l_align); None is Eq. 35-36 as printed",
    )

    # --- fpro preset only ----------------------------------------------------------------
    w_goal: float = Field(
        0.1, ge=0, description="potential weight per mm of distance to the approach segment"
    )
    w_entry: float = Field(
        0.1, ge=0, description="potential weight per mm of turning arc still needed"
    )
    setback_mm: float | None = Field(
        None, gt=0, description="approach point behind the port along -T_tar; None: R_min"
    )
    r_success: float = Field(20.0, ge=0, description="paid once on a successful route")
    eps_angle_deg: float = Field(
        5.0, gt=0, le=180, description="largest end-angle error of a successful route, deg"
    )
    shaping_gamma: float = Field(
        1.0, gt=0, le=1, description="gamma of F = gamma Phi(s') - Phi(s) (see shaping)"
    )

    guide: Literal["none", "route"] = Field(
        "route",
        description="route: progress along a guide route when the environment is given one "
        "(fpro.agents.train builds it: the closed search or free-space pipe, "
        "fpro.agents.envs.guide_route); "
        "none, or no guide given: the potential of the port's approach segment",
    )
    guide_lateral: float = Field(
        1.0, ge=0, description="weight of the distance to the guide, relative to w_goal"
    )
    timeout_fails: bool = Field(
        True, description="a route that runs out of steps ends as a failure (terminated, "
        "r_fail) instead of a truncation"
    )
    guide_lookahead_mm: float | None = Field(
        None, gt=0, description="heading target this far ahead along the guide; None: R_min/2"
    )

    terminal_potential: Literal["keep", "zero"] = Field(
        "keep",
        description="Phi of an episode's last state: keep (a failure far from the port "
        "pays it) or zero (Ng et al.'s convention: every terminated route earns -Phi(s_0))",
    )

    @model_validator(mode="before")
    @classmethod
    def _preset_defaults(cls, data: Any) -> Any:
        if isinstance(data, dict):
            preset = data.get("preset", "fpro")
            if preset in PRESET_DEFAULTS:
                data = {**PRESET_DEFAULTS[preset], **data}
        return data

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
    max_steps: int | None = Field(
        None,
        ge=1,
        description="truncation horizon; None: from the task (``horizon_steps``), at "
        "least Table 1's 64",
    )
    horizon_factor: float = Field(
        2.0, ge=1, description="max_steps = factor x estimated route length / s_max (None)"
    )
    action_map: Literal["feasible", "box"] = Field(
        "feasible",
        description="feasible: kappa, tau of a node inside the Eq. 11 disk intersected with "
        "the Eq. 20 box (MVR 0 by construction); box: the Eq. 20 box (the paper)",
    )
    goal_frame: Literal["world", "local"] = Field(
        "world",
        description="world: goal offset and T_tar - T in world axes (Eq. 21-22); local: "
        "goal, T_tar and the approach point in the pipe's (T, N, B) frame",
    )
    guide_points: int = Field(
        3, ge=0, le=8,
        description="look-ahead points of the guide in the observation (reward.guide = "
        "route): at R_min/4, R_min/2, R_min, 2 R_min, ...; 0: none",
    )
    guide_starts: float = Field(
        0.5, ge=0, lt=1,
        description="with a guide route: the fraction of training episodes that start at a "
        "random point of the guide, along it (the rest, and every evaluation, start at the "
        "port)",
    )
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
    def from_stored(cls, data: dict[str, Any]) -> EnvConfig:
        """The config stored with a policy or a run. Files written before the reward
        presets existed carry no ``action_map``: they were trained on the paper's reward
        and action box, and are read so; files written before the guided reward carry no
        ``reward.guide``: trained without a guide, with timeouts as truncations."""
        data = dict(data)
        reward = dict(data.get("reward") or {})
        if "action_map" not in data:
            data["action_map"] = "box"
            reward = {"preset": "paper", **reward}
        if "guide" not in reward:
            reward = {"guide": "none", "timeout_fails": False, **reward}
        data["reward"] = reward
        return cls.model_validate(data)

    @classmethod
    def from_yaml(cls, path: str | Path) -> EnvConfig:
        """Load a YAML (or JSON) file; errors name the file, the field and the value."""
        return cls.from_dict(read_mapping(path), file=path)

    @classmethod
    def from_dict(cls, data: Any, *, file: str | Path | None = None) -> EnvConfig:
        """Validate a mapping; a bad field raises InputError naming it."""
        return validated(cls, data, file=file)


def env_config_for_preset(preset: Preset) -> EnvConfig:
    """The whole environment of a reward preset: ``fpro`` is the defaults; ``paper`` is
    Eq. (25)-(36) as printed with the Eq. (20) action box and Table 1's 64 steps."""
    if preset == "paper":
        return EnvConfig(reward=RewardConfig(preset="paper"), action_map="box", max_steps=64)
    return EnvConfig()
