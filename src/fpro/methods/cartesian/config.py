"""Typed configuration of the Cartesian NURBS routers SLPR and m-SLPR (Section 4.2).

The paper names SLPR's ingredients (cubic NURBS, a maximum-curvature penalty, PPO) and
m-SLPR's changes (quartic NURBS for C^3, the minimum bending radius of Eq. 11 as a
penalty) but not their parameters; the values here are documented choices. The reward
weights default to FPRO's (``fpro.env.config.RewardConfig``) so both routers trade length
against collisions at the same rates: FPRO charges ``w_obs`` per colliding fraction of a
segment of at most ``s_max`` = 20 mm, here ``w_obs`` per 20 mm of colliding curve, and
likewise ``w_manuf`` per 20 mm of curve breaking the constraint and ``w_len`` per mm.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from fpro.env.config import EnvConfig, RewardConfig

_FPRO_ENV = EnvConfig()
_FPRO_REWARD = RewardConfig()

Constraint = Literal["max_curvature", "eq11"]


class SplineRewardConfig(BaseModel):
    """Objective of one curve, Phi = -(w_len L + w_obs L_obs / s_ref + w_manuf L_bad / s_ref)
    (L: length, L_obs: length closer than the tube radius to an obstacle, L_bad: length
    breaking the constraint, all mm); each step is paid the change of Phi and a
    collision-free final curve earns ``r_bonus``."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    w_len: float = Field(_FPRO_REWARD.w_len, ge=0, description="per mm of curve (Eq. 29)")
    w_obs: float = Field(_FPRO_REWARD.w_obs, ge=0, description="per s_ref mm colliding (Eq. 30)")
    w_manuf: float = Field(
        _FPRO_REWARD.w_manuf, ge=0, description="per s_ref mm breaking the constraint (Eq. 31)"
    )
    s_ref_mm: float = Field(_FPRO_ENV.s_max_mm, gt=0, description="FPRO's segment length s_max")
    r_bonus: float = Field(_FPRO_REWARD.r_bonus, ge=0, description="collision-free final curve")


class SplineRouterConfig(BaseModel):
    """The Cartesian routing MDP: a clamped NURBS whose free control points the agent
    places one per step (see ``fpro.methods.cartesian.core``)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    degree: int = Field(3, ge=2, le=5, description="3: SLPR (cubic), 4: m-SLPR (quartic, C^3)")
    constraint: Constraint = Field(
        "max_curvature",
        description="penalised rule: kappa <= 1/R_min (SLPR) or Eq. 11 (m-SLPR)",
    )
    n_free: int = Field(8, ge=1, le=64, description="free control points = steps per episode")
    port_handle_mm: float = Field(
        40.0, gt=0, description="fixed control points this far along the port directions"
    )
    step_mm: float = Field(
        60.0, gt=0, description="largest displacement per axis of a control point (a = +-1)"
    )
    weight_range: tuple[float, float] = Field(
        (0.5, 2.0), description="NURBS weight of a placed point (geometric in the action)"
    )
    samples_per_span: int = Field(24, ge=2, le=1000, description="curve samples per knot span")
    ray_range_mm: float = Field(_FPRO_ENV.ray_range_mm, gt=0, description="range of the rays")
    obs_dist_scale_mm: float = Field(
        _FPRO_ENV.obs_dist_scale_mm, gt=0, description="offsets are divided by this"
    )
    record_episodes: bool = Field(False, description="keep every finished curve")
    reward: SplineRewardConfig = SplineRewardConfig()

    @model_validator(mode="after")
    def _check(self) -> SplineRouterConfig:
        lo, hi = self.weight_range
        if not 0 < lo <= 1 <= hi:
            raise ValueError(f"weight_range must satisfy 0 < low <= 1 <= high, got {lo, hi}")
        return self

    @classmethod
    def slpr(cls, **overrides: object) -> SplineRouterConfig:
        """SLPR: cubic NURBS, maximum-curvature penalty."""
        return cls(**{"degree": 3, "constraint": "max_curvature", **overrides})

    @classmethod
    def m_slpr(cls, **overrides: object) -> SplineRouterConfig:
        """m-SLPR: quartic NURBS (C^3), minimum bending radius of Eq. 11 as the penalty."""
        return cls(**{"degree": 4, "constraint": "eq11", **overrides})
