"""Springback calibration from a scan (beyond the paper, Section 4.4's discussion).

A bent tube springs back: the manufactured curvature is a fraction ``c_kappa`` of the
curvature the die was set for, and torsion likewise ``c_tau``. The factors are estimated by
least squares: the design's nodes scaled by ``(c_kappa, c_tau)`` and re-integrated (Eq. 12;
the zero-slope Hermite profile of Eq. 17-18 is linear in its node values, so this scales
kappa(s) and tau(s)) must match the measured core axis point for point by arc length
(bending keeps the centre line's length), after the best rigid alignment (Kabsch) and with
a free arc-length shift. The fit does not use the registration: a start is found on a grid
of ``c_kappa`` with the arc-length search of :func:`fpro.validate.register.fit_by_arc_length`
(both directions, a grid of shifts), then refined by ``scipy.optimize.least_squares``.

The correction for the next pipe is ``K = K_previous / c_kappa``: ``fpro machine ...
--springback K`` multiplies the curvature fed to the die by K.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from trimesh.registration import procrustes

from fpro.geometry.path import PipePath
from fpro.validate.polyline import interpolate, resample
from fpro.validate.register import RegistrationConfig, fit_by_arc_length

#: Model sampling for the fit, mm (linear interpolation error ~ kappa h^2 / 8, negligible).
_MODEL_SPACING_MM = 1.0
#: Arc-length step of the compared points, mm.
_FIT_SPACING_MM = 2.0
#: Start values of c_kappa tried before the least-squares refinement.
_GRID = np.round(np.arange(0.7, 1.301, 0.05), 2)
#: The refined arc-length shift stays within this distance of the grid's, mm.
_SHIFT_MARGIN_MM = 20.0
#: Below this total turning angle (rad) of the compared design part, c_kappa is not
#: identifiable; below this total twist (rad), c_tau is held at 1.
_MIN_TURNING_RAD = 0.1
_MIN_TWIST_RAD = 0.1
#: Search bounds of the scale factors.
_SCALE_BOUNDS = (0.5, 2.0)


def springback_path(path: PipePath, kappa_scale: float, tau_scale: float) -> PipePath:
    """``path`` with its curvature nodes times ``kappa_scale`` and torsion nodes times
    ``tau_scale`` (same start pose and diameter)."""
    return dataclasses.replace(
        path,
        nodes_kappa=np.asarray(path.nodes_kappa) * kappa_scale,
        nodes_tau=np.asarray(path.nodes_tau) * tau_scale,
    )


@dataclass(frozen=True)
class SpringbackEstimate:
    """Measured springback of the core and the die correction derived from it."""

    kappa_scale: float | None  #: manufactured / designed curvature (None: not identifiable)
    tau_scale: float | None  #: manufactured / designed torsion (None: held at 1)
    K: float | None  #: springback correction for the next pipe, ``K_previous / kappa_scale``
    K_previous: float
    rms_design_mm: float | None  #: rigid-aligned RMS of measured vs. design (factors 1)
    rms_fit_mm: float | None  #: rigid-aligned RMS of measured vs. the fitted springback model
    reversed: bool  #: the measured axis runs against the design
    shift_mm: float  #: measured arc length u (after reversal) faces design s = u - shift_mm

    def as_dict(self) -> dict[str, float | bool | None]:
        return dataclasses.asdict(self)


def _aligned_residual(model: np.ndarray, measured: np.ndarray) -> np.ndarray:
    matrix = procrustes(model, measured, reflection=False, scale=False, return_cost=False)
    return model @ matrix[:3, :3].T + matrix[:3, 3] - measured


def estimate_springback(
    path: PipePath, measured: np.ndarray, K_previous: float = 1.0
) -> SpringbackEstimate:
    """Fit ``(c_kappa, c_tau)`` so the springback model of ``path`` matches ``measured``.

    ``measured (m, 3)`` is the measured core axis (any frame, either direction). ``c_tau``
    is held at 1 when the design part has less than ``_MIN_TWIST_RAD`` of total twist, and
    nothing is estimated below ``_MIN_TURNING_RAD`` of total turning.
    """
    reg_cfg = RegistrationConfig()
    _, pts = resample(measured, _FIT_SPACING_MM)
    step = float(np.linalg.norm(pts[1] - pts[0]))
    s_ref = np.arange(0.0, path.length + 1e-9, step)

    def model(c_kappa: float, c_tau: float, s: np.ndarray) -> np.ndarray:
        smp = springback_path(path, c_kappa, c_tau).sample(_MODEL_SPACING_MM)
        return interpolate(smp.s, smp.xyz, np.clip(s, 0.0, path.length))

    grid = [(fit_by_arc_length(pts, model(c, 1.0, s_ref), step, reg_cfg), c) for c in _GRID]
    start, c0 = min(grid, key=lambda item: item[0].cost)
    if start.overlap[1] - start.overlap[0] < 3:  # too short an axis to compare
        return SpringbackEstimate(None, None, None, K_previous, None, None, False, 0.0)
    cand = pts[::-1] if start.reversed else pts
    # Keep the compared points fixed; trim a margin so the shift can move within it.
    keep = int(np.ceil(_SHIFT_MARGIN_MM / step))
    lo, hi = start.overlap[0] + keep, start.overlap[1] - keep
    if hi - lo < 3:
        lo, hi = start.overlap
    idx = np.arange(lo, hi)
    target = cand[idx]
    s_base = (idx - start.shift) * step
    dense = path.sample(_MODEL_SPACING_MM)
    part = (dense.s >= s_base[0]) & (dense.s <= s_base[-1])
    turning = float(np.trapezoid(dense.kappa[part], dense.s[part]))
    twist = float(np.trapezoid(np.abs(dense.tau[part]), dense.s[part]))
    fit_tau = twist >= _MIN_TWIST_RAD
    scale = 1.0 / np.sqrt(len(idx))

    def residual(x: np.ndarray) -> np.ndarray:
        c_kappa, c_tau = np.exp(x[0]), (np.exp(x[1]) if fit_tau else 1.0)
        return scale * _aligned_residual(model(c_kappa, c_tau, s_base + x[-1]), target).ravel()

    n_par = 3 if fit_tau else 2
    rms_design = float(np.linalg.norm(residual(np.zeros(n_par))))
    if turning < _MIN_TURNING_RAD:
        return SpringbackEstimate(
            None, None, None, K_previous, rms_design, rms_design, start.reversed,
            start.shift * step,
        )  # fmt: skip
    lo_b, hi_b = np.log(_SCALE_BOUNDS)
    x0 = np.array([np.log(c0)] + [0.0] * (n_par - 1))
    margin = keep * step
    bounds = ([lo_b] * (n_par - 1) + [-margin], [hi_b] * (n_par - 1) + [margin])
    x_scale = [0.05] * (n_par - 1) + [1.0]
    sol = least_squares(residual, x0, bounds=bounds, x_scale=x_scale)
    c_kappa = float(np.exp(sol.x[0]))
    return SpringbackEstimate(
        kappa_scale=c_kappa,
        tau_scale=float(np.exp(sol.x[1])) if fit_tau else None,
        K=K_previous / c_kappa,
        K_previous=K_previous,
        rms_design_mm=rms_design,
        rms_fit_mm=float(np.linalg.norm(sol.fun)),
        reversed=start.reversed,
        shift_mm=start.shift * step - float(sol.x[-1]),
    )
