"""Manufacturability of a κ(s), τ(s) profile: Eq. (11), the die bound, continuity, MVR.

The point-wise tests take arrays of any (broadcastable) shape, so a batched routing
environment can call them on ``(B, n)`` samples without a loop. :func:`manufacturability`
checks one sampled path and names the points that break each rule.

Rules (a straight point, κ = τ = 0 up to rounding, breaks none of them):

* ``min_radius``: Eq. (11), ``R0 = κ/(κ²+τ²) ≥ R_min``
  (:func:`fpro.manufacturing.feasible.eq11_ok`); κ = 0 < |τ| (R0 = 0) fails.
* ``die_size``: ``k·A0/R ≤ 1`` with R per ``MachineParams.radius_form`` (Section 2).
* ``kappa_continuity`` / ``tau_continuity``: a jump between consecutive samples,
  ``|Δκ| > max_slope · Δs`` (Section 2: κ and τ must be continuous).

The manufacturability violation rate MVR is the percentage of sample points that break
``min_radius`` or ``die_size`` (Section 4.2).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import BaseModel, ConfigDict, Field

from fpro.errors import InputError
from fpro.manufacturing.feasible import eq11_ok
from fpro.manufacturing.freebend import FloatArray, die_ratio, helix_microelement, validate_profile
from fpro.manufacturing.params import BendLimits, MachineParams

BoolArray = NDArray[np.bool_]

#: Absolute slack of the continuity test (1/mm), far below any real jump.
_JUMP_ATOL = 1e-12
#: Peak slope of the zero-end-slope cubic Hermite step 3u² − 2u³ over u ∈ [0, 1] (Eq. 17-18).
_HERMITE_PEAK_SLOPE = 1.5

RULES: dict[str, str] = {
    "min_radius": "Eq. 11: helix radius R0 = kappa/(kappa^2+tau^2) below R_min",
    "die_size": "die-size bound k*A0/R > 1 (no arcsin in Eq. 8)",
    "kappa_continuity": "curvature jumps between consecutive samples",
    "tau_continuity": "torsion jumps between consecutive samples",
}
#: The rules that count towards MVR.
MVR_RULES: tuple[str, ...] = ("min_radius", "die_size")


class ContinuityLimits(BaseModel):
    """Tolerance of the continuity test: the steepest κ or τ slope still called continuous.

    A zero-end-slope cubic Hermite segment (Eq. 17-18) that sweeps the whole node range of
    ``BendLimits`` (Eq. 20) over ``min_ramp_mm`` has peak slope 1.5·range/min_ramp_mm;
    anything steeper between two samples counts as a jump. With the defaults
    (R_min = 100 mm, 5 mm) that is 0.003 per mm², so a jump of Δκ is caught at sample
    spacing h when Δκ > 0.003·h.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    min_ramp_mm: float = Field(5.0, gt=0, allow_inf_nan=False)

    def max_slopes(self, limits: BendLimits) -> tuple[float, float]:
        """(max |dκ/ds|, max |dτ/ds|) in 1/mm²."""
        (k_lo, k_hi), (t_lo, t_hi) = limits.kappa_range, limits.tau_range
        scale = _HERMITE_PEAK_SLOPE / self.min_ramp_mm
        return scale * (k_hi - k_lo), scale * (t_hi - t_lo)


def die_ok(kappa: ArrayLike, tau: ArrayLike, params: MachineParams) -> BoolArray:
    """Die-size bound ``k·A0/R ≤ 1`` point-wise (any shape). Straight points pass."""
    return die_ratio(kappa, tau, params) <= 1.0


def mvr_violations(
    kappa: ArrayLike, tau: ArrayLike, limits: BendLimits, params: MachineParams
) -> BoolArray:
    """Point-wise mask of the MVR rules: Eq. (11) or the die bound broken (any shape)."""
    return ~(eq11_ok(kappa, tau, limits.R_min_mm) & die_ok(kappa, tau, params))


def mvr_percent(
    kappa: ArrayLike,
    tau: ArrayLike,
    limits: BendLimits,
    params: MachineParams,
    *,
    axis: int = -1,
) -> FloatArray:
    """Manufacturability violation rate: percent of samples along ``axis`` that violate.

    ``kappa``, ``tau``: samples of shape ``(..., n)`` (batch axes first); returns ``(...)``.
    """
    return 100.0 * np.mean(mvr_violations(kappa, tau, limits, params), axis=axis)


def jumps(s: ArrayLike, values: ArrayLike, max_slope: float) -> BoolArray:
    """Mask (n,) of samples i ≥ 1 where ``|v_i − v_{i−1}| > max_slope·(s_i − s_{i−1})``."""
    s = np.asarray(s, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    step = np.abs(np.diff(values)) > max_slope * np.diff(s) + _JUMP_ATOL
    return np.concatenate(([False], step))


@dataclass(frozen=True)
class Violation:
    """One contiguous run of samples ``first..last`` breaking ``rule``.

    For the continuity rules sample i stands for the step from sample i − 1 to i, and
    ``s_start_mm`` is the arc length of sample ``first − 1``.
    """

    rule: str
    first: int
    last: int
    s_start_mm: float
    s_end_mm: float
    worst: float  #: R0 (mm) for min_radius, k*A0/R for die_size, |jump| (1/mm) otherwise
    worst_s_mm: float

    @property
    def count(self) -> int:
        return self.last - self.first + 1

    def to_json(self) -> dict[str, Any]:
        return {
            "rule": self.rule,
            "description": RULES[self.rule],
            "first_index": self.first,
            "last_index": self.last,
            "count": self.count,
            "s_start_mm": self.s_start_mm,
            "s_end_mm": self.s_end_mm,
            "worst": _json_float(self.worst),
            "worst_s_mm": self.worst_s_mm,
        }

    def __str__(self) -> str:
        return (
            f"{self.rule}: samples {self.first}..{self.last} "
            f"(s = {self.s_start_mm:.3f}..{self.s_end_mm:.3f} mm), worst {self.worst:.6g} "
            f"at s = {self.worst_s_mm:.3f} mm"
        )


def _json_float(x: float) -> float | str:
    return x if np.isfinite(x) else ("inf" if x > 0 else "-inf")


def _runs(mask: BoolArray) -> list[tuple[int, int]]:
    """Inclusive (first, last) index pairs of the True runs of a 1-D mask."""
    edges = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    return [(int(a), int(b)) for a, b in zip(starts, ends, strict=True)]


@dataclass(frozen=True)
class ManufacturabilityReport:
    """Which samples of one path break which rule, and the resulting MVR."""

    s: FloatArray
    masks: dict[str, BoolArray]  #: rule name -> (n,) mask, keys as in :data:`RULES`
    scores: dict[str, FloatArray]  #: rule name -> (n,) value whose extreme is "worst"

    @property
    def mvr_percent(self) -> float:
        bad = np.logical_or.reduce([self.masks[r] for r in MVR_RULES])
        return float(100.0 * np.mean(bad))

    @property
    def ok(self) -> bool:
        return not any(mask.any() for mask in self.masks.values())

    def violations(self) -> list[Violation]:
        """Every contiguous run of violating samples, rule by rule."""
        out: list[Violation] = []
        for rule, mask in self.masks.items():
            score = self.scores[rule]
            for first, last in _runs(mask):
                seg = score[first : last + 1]
                j = first + int(np.argmin(seg) if rule == "min_radius" else np.argmax(seg))
                lo = first - 1 if rule.endswith("_continuity") else first
                out.append(
                    Violation(
                        rule=rule,
                        first=first,
                        last=last,
                        s_start_mm=float(self.s[lo]),
                        s_end_mm=float(self.s[last]),
                        worst=float(score[j]),
                        worst_s_mm=float(self.s[j]),
                    )
                )
        return out


def manufacturability(
    s: ArrayLike,
    kappa: ArrayLike,
    tau: ArrayLike,
    limits: BendLimits,
    params: MachineParams,
    *,
    springback: float = 1.0,
    continuity: ContinuityLimits | None = None,
) -> ManufacturabilityReport:
    """Check one sampled path (shape ``(n,)``) against every rule of this module.

    Eq. (11) and continuity are judged on the designed profile; the die bound on the
    profile fed to the die, whose curvature is ``springback · κ`` (the bend before the pipe
    springs back).
    """
    s, kappa, tau = validate_profile(s, kappa, tau)
    if not (np.isfinite(springback) and springback > 0.0):
        raise InputError("must be a finite number > 0", field="springback", value=springback)
    max_dk, max_dt = (continuity or ContinuityLimits()).max_slopes(limits)
    R0, _ = helix_microelement(kappa, tau)
    ratio = die_ratio(springback * kappa, tau, params)
    jump_k = np.concatenate(([0.0], np.abs(np.diff(kappa))))
    jump_t = np.concatenate(([0.0], np.abs(np.diff(tau))))
    masks = {
        "min_radius": ~eq11_ok(kappa, tau, limits.R_min_mm),
        "die_size": ~(ratio <= 1.0),
        "kappa_continuity": jumps(s, kappa, max_dk),
        "tau_continuity": jumps(s, tau, max_dt),
    }
    scores = {
        "min_radius": R0,
        "die_size": ratio,
        "kappa_continuity": jump_k,
        "tau_continuity": jump_t,
    }
    return ManufacturabilityReport(s=s, masks=masks, scores=scores)
