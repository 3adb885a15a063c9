"""Typed settings of the exact port closure (docs/refinement.md).

The default tolerances are 0.5 mm and 0.5°. The node-length bounds bracket the
paper's action range ``s_{t+1} ∈ (0, s_max]`` with s_max = 20 mm (Table 1) so that the
refined nodes stay as fine as the policy's; ``ds_max_mm`` lets a node stretch to three
policy steps.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from fpro.io import read_mapping, validated


class ClosureConfig(BaseModel):
    """Settings of :func:`fpro.refine.close_route`."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    position_tol_mm: float = Field(0.5, gt=0, allow_inf_nan=False,
                                   description="allowed end position error, mm")
    angle_tol_deg: float = Field(0.5, gt=0, lt=180, allow_inf_nan=False,
                                 description="allowed end tangent error, degrees")
    free_node_stages: tuple[int, ...] = Field(
        (3, 6, 12), min_length=1,
        description="number of trailing route nodes freed in each attempt, in order")
    free_all_final: bool = Field(
        True, description="last attempt frees every node after the first and theta (Eq. 23)")
    coarse_spacing_mm: float = Field(5.0, gt=0, allow_inf_nan=False,
                                     description="sample spacing inside the optimiser, mm")
    verify_spacing_mm: float = Field(1.0, gt=0, allow_inf_nan=False,
                                     description="sample spacing of the final verification, mm")
    # 6 mm > the machine's continuity ramp (fpro.manufacturing.constraints.ContinuityLimits,
    # 5 mm): a freed segment may sweep the whole kappa or tau range without a die jump. At
    # 2 mm the appended kappa -> 0 ramp came out 3-4 mm long on 6 of the 8 aeroengine pipes
    # and the die program flagged a curvature jump there (peak die speeds 9-14 mm/s).
    ds_min_mm: float = Field(6.0, gt=0, allow_inf_nan=False,
                             description="shortest refined segment between two nodes, mm")
    ds_max_mm: float = Field(60.0, gt=0, allow_inf_nan=False,
                             description="longest segment between two refined nodes, mm")
    ds_stretch: float = Field(1.5, ge=1, allow_inf_nan=False,
                              description="a freed route segment may grow to this factor")
    ramp_guess_mm: float = Field(10.0, gt=0, allow_inf_nan=False,
                                 description="initial length of the appended kappa -> 0 ramp, mm")
    min_lead_out_mm: float = Field(5.0, gt=0, allow_inf_nan=False,
                                   description="shortest straight lead-out into the port, mm")
    safety_margin_mm: float = Field(
        0.25, ge=0, allow_inf_nan=False,
        description="clearance the fine check demands beyond the pipe radius, mm: covers the "
        "collision field's interpolation error near surfaces (0.24 mm measured on "
        "aeroengine against the exact geometry)")
    collision_margin_mm: float = Field(
        0.5, ge=0, allow_inf_nan=False,
        description="extra clearance demanded at the coarse samples, mm (above the safety "
        "margin, so that the fine check passes between them)")
    collision_weight: float = Field(10.0, gt=0, allow_inf_nan=False,
                                    description="weight of a 1 mm penetration vs 1 tolerance")
    manufacturing_weight: float = Field(100.0, gt=0, allow_inf_nan=False,
                                        description="weight of the Eq. 19 node penalty")
    radius_margin: float = Field(
        1e-3, ge=0, lt=0.5, allow_inf_nan=False,
        description="relative margin on R_min used inside the optimiser (Eq. 11)")
    max_evaluations: int = Field(
        60, ge=1, description="residual evaluations per attempt (least_squares max_nfev)")
    final_max_evaluations: int = Field(
        200, ge=1, description="residual evaluations per attempt of the last stage, which "
        "frees every node (and theta): many more unknowns than the tail stages")
    method: Literal["magnus", "rk4"] = "magnus"

    @model_validator(mode="after")
    def _check(self) -> ClosureConfig:
        if any(m < 1 for m in self.free_node_stages):
            raise ValueError(f"free_node_stages must be >= 1, got {self.free_node_stages}")
        if not self.ds_min_mm < self.ds_max_mm:
            raise ValueError(f"ds_min_mm ({self.ds_min_mm}) must be < ds_max_mm "
                             f"({self.ds_max_mm})")
        return self


def load_closure_config(file: str | Path) -> ClosureConfig:
    """Read a :class:`ClosureConfig` from YAML (or JSON); InputError on any bad input."""
    return validated(ClosureConfig, read_mapping(file), file=Path(file))
