"""Typed parameters of the free-bending machine and of the manufacturability limits.

Defaults are the paper's (Section 2, Section 4.1, Table 1) where it gives them; ``A0``
is not given in the paper (docs/equations.md, Eq. 1): 40 mm is a documented choice for a 25 mm tube
(k*A0/R_min = 0.6 < 1 at the paper's k = 1.5 and R_min = 100 mm).
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

RadiusForm = Literal["helix", "bending"]


class ChatterLimits(BaseModel):
    """Thresholds of the chatter check (``fpro.manufacturing.chatter``,
    docs/manufacturing.md). The swings are about 5 % of the die's travel at R_min with the
    default machine (U_y 20 mm, α_A 36.9°); ``max_reversals`` per window allows a bend's
    own up-and-down and two bends in a row, not a die swinging back and forth."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    reversal_mm: float = Field(1.0, gt=0, description="least X, Y swing that counts, mm")
    reversal_deg: float = Field(2.0, gt=0, description="least A, B swing that counts, deg")
    window_mm: float | None = Field(
        None, gt=0, description="window of pusher travel, mm (None: the die's transition "
        "length k*A0, over which one die pose shapes the tube)")
    max_reversals: int = Field(2, ge=0, description="most reversals of one axis per window")
    snap_mm: float = Field(5.0, gt=0, description="least X, Y step that can be a snap, mm")
    snap_deg: float = Field(5.0, gt=0, description="least A, B step that can be a snap, deg")
    snap_ratio: float = Field(
        4.0, gt=1, description="a snap's rate |dq/dz| over each neighbouring step's rate")

    def amplitude(self, axis: str) -> float:
        """Reversal threshold of ``axis`` in its inside unit (mm or rad)."""
        return self.reversal_mm if axis in ("x", "y") else math.radians(self.reversal_deg)

    def snap(self, axis: str) -> float:
        """Snap threshold of ``axis`` in its inside unit (mm or rad)."""
        return self.snap_mm if axis in ("x", "y") else math.radians(self.snap_deg)


class AxisLimits(BaseModel):
    """Speed and acceleration limits of the machine's axes, honoured by slowing the feed
    (``fpro.manufacturing.feed``). The paper gives none; the defaults are a documented
    choice for a small free-bending machine (docs/manufacturing.md): die translation X/Y
    20 mm/s and 200 mm/s², die rotation A/B 30 °/s and 300 °/s², pusher acceleration
    50 mm/s²."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    xy_speed_mm_s: float = Field(20.0, gt=0, description="die translation X, Y speed, mm/s")
    xy_acceleration_mm_s2: float = Field(200.0, gt=0, description="X, Y acceleration, mm/s²")
    ab_speed_deg_s: float = Field(30.0, gt=0, description="die rotation A, B speed, deg/s")
    ab_acceleration_deg_s2: float = Field(300.0, gt=0, description="A, B acceleration, deg/s²")
    feed_acceleration_mm_s2: float = Field(50.0, gt=0, description="pusher Z acceleration")
    chatter: ChatterLimits = ChatterLimits()

    def of(self, axis: str) -> tuple[float, float]:
        """(speed, acceleration) limit of axis ``x``, ``y`` (mm) or ``a``, ``b`` (rad)."""
        if axis in ("x", "y"):
            return self.xy_speed_mm_s, self.xy_acceleration_mm_s2
        if axis in ("a", "b"):
            return math.radians(self.ab_speed_deg_s), math.radians(self.ab_acceleration_deg_s2)
        raise KeyError(axis)


class MachineParams(BaseModel):
    """Die-mapping parameters of Eq. (1)-(10).

    ``radius_form`` selects the radius used in alpha_A = arcsin(k*A0/R): ``"helix"`` is
    the paper's helix base radius R0 = kappa/(kappa^2+tau^2) (Eq. 7-8); ``"bending"`` uses
    the local bending radius 1/kappa (free-bending practice; docs/equations.md, Eq. 1 and 8).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    k: float = Field(1.5, gt=0, description="springback correction factor of the die mapping")
    A0_mm: float = Field(40.0, gt=0, description="distance between bending die and guider, mm")
    v_z_mm_s: float = Field(1.5, gt=0, description="pusher feed speed, mm/s (the most)")
    radius_form: RadiusForm = "helix"
    axes: AxisLimits = AxisLimits()


class BendLimits(BaseModel):
    """Manufacturability limits: minimum bending radius (Eq. 11) and node ranges (Eq. 19-20).

    ``kappa_range`` and ``tau_range`` default to the relaxed, decoupled bounds of Eq. (20):
    ``[0, 1/R_min]`` and ``[-1/(2 R_min), 1/(2 R_min)]`` (per mm), i.e. the paper's
    [0, 0.01] and [-0.005, 0.005] for R_min = 100 mm.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    R_min_mm: float = Field(100.0, gt=0, description="minimum manufacturable bending radius, mm")
    kappa_range: tuple[float, float] | None = None
    tau_range: tuple[float, float] | None = None
    bend_reversal: bool = Field(
        False, description="the die may pass through its centre and bend the other way: "
        "kappa takes either sign, |kappa| in kappa_range (docs/manufacturing.md)")
    torsion_ratio_max: float = Field(
        2.0, gt=0, description="largest |tau| / |kappa| of a refined node: the helix form's "
        "die offset k A0 (kappa^2 + tau^2) / kappa (Eq. 8) then vanishes as kappa -> 0, so the "
        "die returns to its centre where the tube runs straight (docs/equations.md)")

    @model_validator(mode="after")
    def _fill_ranges(self) -> BendLimits:
        if self.kappa_range is None:
            object.__setattr__(self, "kappa_range", (0.0, 1.0 / self.R_min_mm))
        if self.tau_range is None:
            half = 0.5 / self.R_min_mm
            object.__setattr__(self, "tau_range", (-half, half))
        lo, hi = self.kappa_range
        if not (0.0 <= lo < hi):
            raise ValueError(f"kappa_range must satisfy 0 <= low < high, got {self.kappa_range}")
        lo, hi = self.tau_range
        if not lo < hi:
            raise ValueError(f"tau_range must satisfy low < high, got {self.tau_range}")
        return self

    @property
    def signed_kappa_range(self) -> tuple[float, float]:
        """The range of signed κ: ``kappa_range``, mirrored about 0 with bend reversal."""
        lo, hi = self.kappa_range  # type: ignore[misc]
        return (-hi, hi) if self.bend_reversal else (lo, hi)
