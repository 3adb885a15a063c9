"""Validation of a manufactured pipe against its design (Section 4.4, Table 4, Fig. 12).

scan -> axis (detection sphere, scanner frame) -> springback fit (arc-length match to the
scaled design) -> registration (coarse by that match, then ICP) -> transitions trimmed ->
deviation and similarity of the complete and the core axis -> checks against tolerances.

Everything is computed here and nothing is written: :mod:`fpro.validate.report` renders
and writes the results, so a failure leaves the output folder untouched.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from fpro.errors import InputError
from fpro.geometry.path import PipePath
from fpro.validate.axis import Axis, AxisConfig, NotATubeError, extract_axis
from fpro.validate.metrics import Similarity, similarity
from fpro.validate.polyline import Polyline, arc_length, interpolate, resample
from fpro.validate.register import Registration, RegistrationConfig, register_axis
from fpro.validate.springback import SpringbackEstimate, estimate_springback

#: Design sampling for exact point-to-curve distances, mm.
_DESIGN_SPACING_MM = 0.5
#: Length units a scan may be in by mistake: name, millimetres per unit.
_UNITS = (("metres", 1000.0), ("centimetres", 10.0), ("inches", 25.4))
#: A tube found in other units must match the design's radius to this share.
_RADIUS_MATCH = 0.15
#: Registered cloud points kept for the HTML view.
_VIEW_POINTS = 20_000


class Checks(BaseModel):
    """Pass/fail tolerances; ``None`` leaves a measure unchecked unless stated."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    apply_to: Literal["core", "complete"] = "core"
    min_lcss: float | None = Field(0.95, ge=0, le=1, description="least LCSS ratio")
    max_frechet_mm: float | None = Field(
        None, gt=0, description="largest Fréchet distance, mm (None: the pipe diameter)"
    )
    max_dtw_mm: float | None = Field(None, gt=0, description="largest DTW, mm")
    max_edr: int | None = Field(None, ge=0, description="largest EDR count")
    acceptance: Literal["shop", "paper"] = Field(
        "shop", description="shop: the axis tolerance max_deviation_mm is checked besides "
        "Table 4's measures; paper: Table 4's LCSS and FD only (passes a 7 % springback)")
    # 1 mm: simulated scans of the design itself (0.2 mm noise, 20 % occlusion, seeds 1-3)
    # measure a core deviation of 0.06-0.10 mm through axis extraction and registration,
    # 3 % torsion springback 1.0 mm, 1 % curvature springback 3.7 mm, 7 % 24.8 mm
    # (docs/validation.md)
    max_deviation_mm: float | None = Field(
        1.0, gt=0, description="tolerance: largest local deviation of the axis after "
        "registration, mm (acceptance shop)")
    max_radius_error: float = Field(
        0.05, gt=0, description="largest |measured - design| / design tube radius"
    )
    min_coverage: float = Field(
        0.9, ge=0, le=1, description="least share of the design length the core covers"
    )


class ValidationConfig(BaseModel):
    """Everything ``fpro validate`` can set, with its default."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    spacing_mm: float = Field(5.0, gt=0, description="arc-length resampling for the metrics")
    lcss_tolerance_mm: float | None = Field(
        None, gt=0, description="LCSS match distance, mm (None: the pipe diameter, as Table 4)"
    )
    edr_tolerance_mm: float | None = Field(
        None, gt=0, description="EDR match distance, mm (None: the LCSS tolerance)"
    )
    trim_start_mm: float | None = Field(
        None, ge=0, description="transition cut at the start, mm (None: automatic)"
    )
    trim_end_mm: float | None = Field(
        None, ge=0, description="transition cut at the end, mm (None: automatic)"
    )
    max_auto_trim_mm: float | None = Field(
        None, ge=0,
        description="largest automatic trim at each end, mm (None: twice the die's "
        "transition length k A0 of the default machine, 120 mm); given trims are not capped",
    )
    previous_springback: float = Field(
        1.0, gt=0, description="--springback K the measured pipe was made with"
    )
    checks: Checks = Checks()
    axis: AxisConfig = AxisConfig()
    registration: RegistrationConfig = RegistrationConfig()


@dataclass(frozen=True)
class Check:
    name: str
    value: float
    limit: float
    relation: Literal["<=", ">="]
    passed: bool


@dataclass(frozen=True)
class Part:
    """The measured and the design axis of the complete or the core pipe."""

    measured: np.ndarray  #: (n, 3) resampled measured axis, design frame
    design: np.ndarray  #: (m, 3) resampled design axis
    deviation: np.ndarray  #: (n,) distance of each measured point to the design curve, mm
    similarity: Similarity

    def summary(self) -> dict[str, object]:
        return {
            **self.similarity.as_dict(),
            "max_deviation_mm": float(self.deviation.max()),
            "mean_deviation_mm": float(self.deviation.mean()),
            "rms_deviation_mm": float(np.sqrt(np.mean(self.deviation**2))),
            "length_mm": float(arc_length(self.measured)[-1]),
        }


@dataclass(frozen=True)
class ValidationResult:
    design_radius_mm: float
    axis: Axis  #: extracted axis (scanner frame)
    registration: Registration
    measured_s: np.ndarray  #: (n,) arc length along the resampled measured axis, mm
    complete: Part
    core: Part
    core_mask: np.ndarray  #: (n,) which points of ``complete.measured`` lie in the core
    trim: dict[str, object]
    springback: SpringbackEstimate
    checks: list[Check]
    view_cloud: np.ndarray  #: (k, 3) registered cloud subsample for the HTML view
    design_dense: np.ndarray  #: (d, 3) design axis for figures
    config: ValidationConfig
    n_points: int

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)


def _extract(points: np.ndarray, radius: float, cfg: AxisConfig, scan: str) -> Axis:
    """Axis of a tube of about ``radius`` mm; a scan in other length units is named."""
    try:
        return extract_axis(points, radius, cfg)
    except NotATubeError as exc:
        reason = str(exc)
    for name, mm_per_unit in _UNITS:
        try:
            other = extract_axis(points, radius / mm_per_unit, cfg)
        except NotATubeError:
            continue
        if abs(other.radius * mm_per_unit - radius) <= _RADIUS_MATCH * radius:
            raise InputError(
                f"units mismatch: the tube radius is {other.radius:.4g} in the scan's units and "
                f"{radius:g} mm in the design: the scan looks like {name} "
                f"(x{mm_per_unit:g} to mm); convert it to millimetres",
                file=scan,
            )
    raise InputError(f"not a tube of diameter {2 * radius:g} mm: {reason}", file=scan)


def _part(
    measured: np.ndarray,
    design: np.ndarray,
    line: Polyline,
    spacing: float,
    lcss_tol: float,
    edr_tol: float,
) -> Part:
    _, m = resample(measured, spacing)
    _, d = resample(design, spacing)
    return Part(m, d, line.closest(m).distance, similarity(m, d, lcss_tol, edr_tol))


def _checks(
    result_parts: dict[str, Part],
    cfg: ValidationConfig,
    diameter: float,
    radius_error: float,
    coverage: float,
    reg: Registration,
) -> list[Check]:
    ch = cfg.checks
    part = result_parts[ch.apply_to]
    summary = part.summary()
    out = [
        Check("registration inliers", reg.inlier_fraction,
              cfg.registration.min_inlier_fraction, ">=",
              reg.inlier_fraction >= cfg.registration.min_inlier_fraction),
        Check("radius error", radius_error, ch.max_radius_error, "<=",
              radius_error <= ch.max_radius_error),
        Check("coverage", coverage, ch.min_coverage, ">=", coverage >= ch.min_coverage),
    ]  # fmt: skip
    limits: list[tuple[str, str, float | None, Literal["<=", ">="]]] = [
        ("LCSS", "lcss", ch.min_lcss, ">="),
        ("FD", "frechet_mm", diameter if ch.max_frechet_mm is None else ch.max_frechet_mm, "<="),
        ("DTW", "dtw_mm", ch.max_dtw_mm, "<="),
        ("ED", "edr", None if ch.max_edr is None else float(ch.max_edr), "<="),
        ("max deviation", "max_deviation_mm",
         ch.max_deviation_mm if ch.acceptance == "shop" else None, "<="),
    ]  # fmt: skip
    for label, key, limit, relation in limits:
        if limit is None:
            continue
        value = float(summary[key])  # type: ignore[arg-type]
        passed = value >= limit if relation == ">=" else value <= limit
        out.append(Check(f"{ch.apply_to} {label}", value, float(limit), relation, passed))
    return out


def _auto_trim_cap(cfg: ValidationConfig) -> float:
    """The largest automatic trim at each end, mm (``ValidationConfig.max_auto_trim_mm``)."""
    if cfg.max_auto_trim_mm is not None:
        return float(cfg.max_auto_trim_mm)
    from fpro.manufacturing.params import MachineParams

    machine = MachineParams()
    return 2.0 * machine.k * machine.A0_mm


def validate_scan(
    path: PipePath,
    points: np.ndarray,
    cfg: ValidationConfig | None = None,
    scan_name: str = "scan",
) -> ValidationResult:
    """Validate the scanned cloud ``points (n, 3)`` (mm, any frame) against ``path``.

    Raises :class:`InputError` (naming ``scan_name``) when the cloud is not a tube of the
    design's diameter (with a hint when it is one in other length units) or when given
    trim lengths leave no core.
    """
    cfg = cfg or ValidationConfig()
    radius = path.diameter / 2.0
    lcss_tol = cfg.lcss_tolerance_mm or path.diameter
    edr_tol = cfg.edr_tolerance_mm or lcss_tol
    axis = _extract(points, radius, cfg.axis, scan_name)
    design_dense = np.asarray(path.sample(_DESIGN_SPACING_MM).xyz)
    line = Polyline(design_dense)
    fit = estimate_springback(path, axis.xyz, cfg.previous_springback)
    reg = register_axis(axis.xyz, line, lcss_tol, cfg.registration, (fit.reversed, fit.shift_mm))
    measured = reg.apply(axis.xyz)
    if fit.reversed:
        measured = measured[::-1]
    u_raw = arc_length(measured)
    # Automatic trim: what the arc-length match puts before s = 0 and after s = L (the
    # straight lead-in and lead-out that free bending adds).
    # A scan supports no more trim than the transitions free bending adds: twice the die's
    # transition length unless the user gives the trim (a scan of another pipe could
    # otherwise lose its mismatching ends as "transitions").
    cap = _auto_trim_cap(cfg)
    auto = (min(max(fit.shift_mm, 0.0), cap),
            min(max(u_raw[-1] - fit.shift_mm - path.length, 0.0), cap))  # fmt: skip
    trim_start = auto[0] if cfg.trim_start_mm is None else cfg.trim_start_mm
    trim_end = auto[1] if cfg.trim_end_mm is None else cfg.trim_end_mm
    if trim_start + trim_end > u_raw[-1] - 2 * cfg.spacing_mm:
        raise InputError(
            f"trimming {trim_start:g} + {trim_end:g} mm leaves no core of the "
            f"{u_raw[-1]:.1f} mm measured axis",
            field="trim",
            value=(trim_start, trim_end),
        )
    inner = (u_raw > trim_start) & (u_raw < u_raw[-1] - trim_end)
    core_ends = interpolate(u_raw, measured, np.array([trim_start, u_raw[-1] - trim_end]))
    core_measured = np.concatenate([core_ends[:1], measured[inner], core_ends[1:]])
    s_a, s_b = np.sort(line.closest(core_ends).s)
    core_design = np.concatenate(
        [interpolate(line.s, line.xyz, np.array([s_a])), line.xyz[(line.s > s_a) & (line.s < s_b)],
         interpolate(line.s, line.xyz, np.array([s_b]))]
    )  # fmt: skip
    complete = _part(measured, design_dense, line, cfg.spacing_mm, lcss_tol, edr_tol)
    core = _part(core_measured, core_design, line, cfg.spacing_mm, lcss_tol, edr_tol)
    s_measured = arc_length(complete.measured)
    core_mask = (s_measured >= trim_start - 1e-9) & (s_measured <= s_measured[-1] - trim_end + 1e-9)
    springback = estimate_springback(path, core_measured, cfg.previous_springback)
    radius_error = abs(axis.radius - radius) / radius
    coverage = float((s_b - s_a) / path.length)
    parts = {"complete": complete, "core": core}
    checks = _checks(parts, cfg, path.diameter, radius_error, coverage, reg)
    rng = np.random.default_rng(0)
    view = points[rng.choice(len(points), min(len(points), _VIEW_POINTS), replace=False)]
    return ValidationResult(
        design_radius_mm=radius,
        axis=axis,
        registration=reg,
        measured_s=s_measured,
        complete=complete,
        core=core,
        core_mask=core_mask,
        trim={"mode_start": "auto" if cfg.trim_start_mm is None else "given",
              "mode_end": "auto" if cfg.trim_end_mm is None else "given",
              "start_mm": float(trim_start), "end_mm": float(trim_end),
              "auto_cap_mm": cap,
              "design_s_mm": [float(s_a), float(s_b)], "coverage": coverage},
        springback=springback,
        checks=checks,
        view_cloud=reg.apply(view),
        design_dense=design_dense,
        config=cfg,
        n_points=len(points),
    )  # fmt: skip
