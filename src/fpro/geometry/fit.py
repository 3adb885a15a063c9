"""Centre-line fitter: any polyline (a search path, a CAD centre line, a scan axis) as
curvature/torsion Hermite nodes of the path format (Eq. 12, 17-18).

The fitted path starts at the polyline's first point along the start direction with
kappa = tau = 0, and ends with kappa = tau = 0 (a straight entry into a port). Its nodes
are spread evenly over the polyline's length (``node_spacing_mm``); the unknowns are the
inner nodes' (kappa, tau) and the start frame's rotation theta (Eq. 23). Every node is
feasible by construction (the parametrisation of ``fpro.env.kernels.scale_actions``'
feasible map): kappa is bounded to its Eq. (20) range and tau = lo + (hi - lo)(z + 1)/2
with z in [-1, 1] and [lo, hi] the tau range ∩ [-reach, reach], reach(kappa) =
min(sqrt(kappa/R_min - kappa^2), torsion_ratio kappa) (``fpro.geometry.reach``), so
Eq. (11) and the torsion cone of ``fpro.manufacturing.feasible.NodeLimits`` hold at every
node and, the feasible set being convex and a zero-slope segment a one-weight blend of its
end nodes, everywhere between them (Eq. 19).

The residuals are the path's positions against the polyline at the same fraction of
their lengths (every ``N_SUB``-th of a segment; the fitted length is free within
``STRETCH`` of the polyline's), and the end tangent against ``end_direction`` when
given, solved by ``scipy.optimize.least_squares`` with a finite-difference Jacobian whose
columns are integrated in one batched call of ``fpro.geometry.frenet.advance_segments``
(one row per perturbed parameter). The result reports its distance to the polyline.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares
from scipy.spatial import cKDTree

from fpro.blas import single_threaded_blas
from fpro.errors import InputError
from fpro.geometry.frenet import advance_segments, rotate_frame_about_tangent
from fpro.geometry.hermite import crossing_tau
from fpro.geometry.path import PipePath, StartPose
from fpro.geometry.reach import tau_reach

FloatArray = NDArray[np.float64]

#: Substeps (and position residuals) per segment.
N_SUB = 4
#: Weight of the end-tangent residual, mm of position per radian.
END_TANGENT_WEIGHT_MM = 200.0
#: Weight of a sample's penetration of the clearance (per mm, against 1 per mm of offset).
CLEARANCE_WEIGHT = 10.0
#: Weight of the torsion where a reversed bend changes sign, mm per unit of tau R_min.
CROSSING_WEIGHT_MM = 1000.0
#: Relative finite-difference step of the Jacobian (of the parameters' unit scale).
FD_STEP = 1e-6
#: Range of the fitted length over the polyline's: the fit may stretch or shrink the
#: pipe (a feasible path rotates its bending plane only by torsion within bends, so it may
#: need more length than a polyline of lines and arcs).
STRETCH = (0.8, 1.5)
#: Start rotations theta tried (evenly about T0) before the fit.
THETA_STARTS = 16
#: Continuation over the polyline's length: shares fitted one after another, each from the
#: previous solution, for polylines longer than ``CONTINUATION_MIN_MM``. A pipe's end
#: depends on every node before it, so one fit of a long polyline from a poor first guess
#: stalls far from it (the second engine's E2-6: 238 mm off at the worst point).
CONTINUATION = (0.25, 0.5, 0.75, 1.0)
CONTINUATION_MIN_MM = 400.0
#: Spacing of the dense polyline samples used to measure the fit error, mm.
ERROR_SPACING_MM = 0.5


@dataclass(frozen=True)
class FitResult:
    """A fitted path and how far it is from its polyline."""

    path: PipePath
    max_error_mm: float  # largest distance of a path sample to the polyline
    rms_error_mm: float
    end_offset_mm: float  # path end to the polyline's last point
    end_angle_deg: float  # path end tangent to end_direction (or the last polyline leg)
    evaluations: int


def _arclength(points: FloatArray) -> FloatArray:
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])


def _polyline_at(points: FloatArray, cum: FloatArray, s: FloatArray) -> FloatArray:
    """Points of the polyline at arc lengths ``s`` (linear within legs)."""
    s = np.clip(s, 0.0, cum[-1])
    return np.stack([np.interp(s, cum, points[:, a]) for a in range(3)], axis=-1)


def _unit(v: ArrayLike) -> FloatArray:
    v = np.asarray(v, float)
    n = np.linalg.norm(v)
    if n < 1e-12:
        raise InputError("must not be zero length", field="direction", value=v.tolist())
    return v / n


class _Problem:
    """The batched forward model: parameters (B, P) -> sample positions and end tangents."""

    def __init__(self, start: FloatArray, frame: FloatArray, length: float, n_seg: int,
                 r_min: float, kappa_range: tuple[float, float],
                 tau_range: tuple[float, float], torsion_ratio: float) -> None:  # fmt: skip
        self.start, self.frame, self.n_seg = start, frame, n_seg
        self.torsion_ratio = min(torsion_ratio, 1e6)
        self.ds = length / n_seg
        self.inv_r = 1.0 / r_min
        self.k_lo, self.k_hi = kappa_range
        self.t_lo, self.t_hi = tau_range
        self.n_inner = n_seg - 1
        self.n_params = 2 + 2 * self.n_inner
        #: kappa is optimised in units of kappa_hi, so all parameters are of order one
        self.k_scale = max(self.k_hi, 1e-12)

    def nodes(self, params: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(theta (B,), kappa (B, n_seg + 1), tau (B, n_seg + 1)) of parameter rows."""
        b = params.shape[0]
        theta = params[:, 0]
        k = np.clip(params[:, 1 : 1 + self.n_inner] * self.k_scale, self.k_lo, self.k_hi)
        z = np.clip(params[:, 1 + self.n_inner : 1 + 2 * self.n_inner], -1.0, 1.0)
        kappa = np.zeros((b, self.n_seg + 1))
        tau = np.zeros((b, self.n_seg + 1))
        kappa[:, 1:-1] = k
        tau[:, 1:-1] = self.tau_of(k, z)
        return theta, kappa, tau

    def bounds(self) -> tuple[FloatArray, FloatArray]:
        """Bounds of the parameters: theta free, kappa / k_scale in range, z in [-1, 1]."""
        lo = np.concatenate([[-np.inf], np.full(self.n_inner, self.k_lo / self.k_scale),
                             np.full(self.n_inner, -1.0), [math.log(STRETCH[0])]])  # fmt: skip
        hi = np.concatenate([[np.inf], np.full(self.n_inner, self.k_hi / self.k_scale),
                             np.full(self.n_inner, 1.0), [math.log(STRETCH[1])]])  # fmt: skip
        return lo, hi

    def segment_length(self, params: FloatArray) -> FloatArray:
        """Segment length (B,) of parameter rows: the polyline's share times the stretch."""
        return self.ds * np.exp(params[:, -1])

    def tau_of(self, k: FloatArray, z: FloatArray) -> FloatArray:
        """tau of nodes with curvature ``k`` and parameter ``z`` in [-1, 1] (feasible)."""
        reach = tau_reach(k, self.inv_r, self.torsion_ratio)
        lo, hi = np.maximum(self.t_lo, -reach), np.minimum(self.t_hi, reach)
        return lo + (np.maximum(hi, lo) - lo) * 0.5 * (np.clip(z, -1.0, 1.0) + 1.0)

    def integrate(self, pos: FloatArray, frame: FloatArray, kappa: FloatArray,
                  tau: FloatArray, length: FloatArray) -> tuple[FloatArray, ...]:  # fmt: skip
        """Integrate rows over the segments (``length`` (B,) each) between node columns of
        ``kappa``, ``tau`` (B, m + 1): samples (B, m * N_SUB, 3), end positions, frames."""
        b, m = kappa.shape[0], kappa.shape[1] - 1
        out = np.empty((b, m * N_SUB, 3))
        for i in range(m):
            res = advance_segments(pos, frame, kappa[:, i], kappa[:, i + 1], tau[:, i],
                                   tau[:, i + 1], length, N_SUB, keep_samples=True)  # fmt: skip
            out[:, i * N_SUB : (i + 1) * N_SUB] = res.points[:, 1:]
            pos, frame = res.position, res.frame
        return out, pos, frame

    def start_frames(self, theta: FloatArray) -> FloatArray:
        frames = rotate_frame_about_tangent(np.repeat(self.frame[None], len(theta), 0), theta)
        return np.ascontiguousarray(frames)

    def forward(self, params: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Sample positions (B, n_seg * N_SUB, 3) and end tangents (B, 3)."""
        theta, kappa, tau = self.nodes(params)
        pos = np.repeat(self.start[None], params.shape[0], axis=0)
        xyz, _, frame = self.integrate(pos, self.start_frames(theta), kappa, tau,
                                       self.segment_length(params))  # fmt: skip
        return xyz, frame[:, 0]


@single_threaded_blas
def fit_centreline(
    points: ArrayLike,
    *,
    r_min_mm: float,
    kappa_range: tuple[float, float],
    tau_range: tuple[float, float],
    diameter: float,
    start_direction: ArrayLike | None = None,
    end_direction: ArrayLike | None = None,
    node_spacing_mm: float = 20.0,
    max_evaluations: int = 200,
    name: str | None = None,
    distance: Callable[[FloatArray], ArrayLike] | None = None,
    clearance_mm: float = 0.0,
    torsion_ratio: float = math.inf,
) -> FitResult:
    """Fit Hermite nodes to the polyline ``points`` (M, 3), mm (module docstring).
    A ``kappa_range`` below 0 allows bend reversal (``BendLimits.signed_kappa_range``;
    τ is then 0 where κ changes sign).

    ``start_direction`` defaults to the first leg, ``end_direction`` (the tangent wanted
    at the end, e.g. into the target port) to the last leg. With ``distance`` (points
    (M, 3) -> signed distances to obstacles, e.g. a scene's collision field) samples
    closer than ``clearance_mm`` are pushed out (``CLEARANCE_WEIGHT`` per mm), so a
    polyline that cuts a corner tighter than the bending radius allows is followed on
    the free side. ``torsion_ratio`` caps |τ| at that multiple of |κ|
    (``BendLimits.torsion_ratio_max``).
    """
    pts = np.asarray(points, float)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 2:
        raise InputError("must be a polyline of at least 2 points (M, 3)", field="points",
                         value=list(pts.shape))  # fmt: skip
    if not np.isfinite(pts).all():
        raise InputError("must be finite", field="points")
    keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-9])
    pts = pts[keep]
    cum = _arclength(pts)
    length = float(cum[-1])
    if length <= 0.0:
        raise InputError("has zero length", field="points")
    t0 = _unit(pts[1] - pts[0] if start_direction is None else start_direction)
    t_end = _unit(pts[-1] - pts[-2] if end_direction is None else end_direction)
    n_seg = max(2, math.ceil(length / node_spacing_mm))
    frame = StartPose.from_direction(pts[0], t0).frame
    problem = _Problem(pts[0], frame, length, n_seg, r_min_mm, kappa_range, tau_range,
                       torsion_ratio)
    s_samples = problem.ds * (np.arange(n_seg * N_SUB) + 1) / N_SUB
    wanted = _polyline_at(pts, cum, s_samples)
    evaluations = 0
    active = np.ones(s_samples.size)  # the samples fitted in this stage (continuation)
    end_weight = 1.0

    def residuals_batch(params: FloatArray) -> FloatArray:
        nonlocal evaluations
        evaluations += params.shape[0]
        xyz, tangent = problem.forward(params)
        res_pos = ((xyz - wanted[None]) * active[None, :, None]).reshape(params.shape[0], -1)
        res_end = end_weight * END_TANGENT_WEIGHT_MM * (tangent - t_end[None])
        blocks = [res_pos, res_end]
        if distance is not None:
            d = np.asarray(distance(xyz.reshape(-1, 3)), float).reshape(xyz.shape[:2])
            blocks.append(CLEARANCE_WEIGHT * active * np.maximum(0.0, clearance_mm - d))
        if kappa_range[0] < 0.0:  # bend reversal: tau = 0 where kappa changes sign
            _, kappa, tau = problem.nodes(params)
            cross = crossing_tau(kappa[:, :-1], tau[:, :-1], kappa[:, 1:], tau[:, 1:])
            blocks.append(CROSSING_WEIGHT_MM * r_min_mm * cross)
        return np.concatenate(blocks, axis=1)

    lo_b, hi_b = problem.bounds()
    x0 = _initial_guess(problem, pts, cum)
    starts = np.repeat(x0[None], THETA_STARTS, axis=0)  # theta: the best of several turns
    starts[:, 0] = np.arange(THETA_STARTS) * (2.0 * math.pi / THETA_STARTS)
    fractions = CONTINUATION if length > CONTINUATION_MIN_MM else (1.0,)
    solution = None
    for fraction in fractions:  # fit a growing share of the polyline, then all of it
        active[:] = s_samples <= fraction * length + 1e-9
        end_weight = 1.0 if fraction >= 1.0 else 0.0
        if solution is None:
            solution = starts[int(np.argmin(np.sum(residuals_batch(starts) ** 2, axis=1)))]
        solution = _batched_lsq(residuals_batch, solution, lo_b, hi_b, max_evaluations)
    theta, kappa, tau = problem.nodes(solution[None])
    path = PipePath(
        nodes_s=problem.segment_length(solution[None])[0] * np.arange(n_seg + 1),
        nodes_kappa=np.clip(kappa[0], *kappa_range),
        nodes_tau=tau[0],
        start=StartPose.from_frame(pts[0], problem.frame),
        diameter=diameter,
        name=name,
        theta=float(theta[0]),
    )
    return _measure(path, pts, cum, t_end, evaluations)


def forward_jacobian(
    residuals: Callable[[FloatArray], FloatArray],
    x: FloatArray,
    upper: FloatArray,
    fd_step: float,
    f0: FloatArray | None = None,
) -> FloatArray:
    """Forward-difference Jacobian (m, n) of a batched residual function (rows of
    parameters (B, n) in, rows of residuals (B, m) out) in ONE call: every column's step
    is a row, steps are relative (``fd_step`` x max(1, |x|)) and turn inwards at an upper
    bound; ``f0`` (the residuals at ``x``) saves its row when known."""
    step = fd_step * np.maximum(1.0, np.abs(x))
    step = np.where(x + step > upper, -step, step)
    rows = x[None] + np.diag(step)
    if f0 is None:
        out = residuals(np.vstack([x[None], rows]))
        f0, fx = out[0], out[1:]
    else:
        fx = residuals(rows)
    return ((fx - f0) / step[:, None]).T


def _batched_lsq(fun_batch: Callable[[FloatArray], FloatArray], x0: FloatArray,
                 lo: FloatArray, hi: FloatArray, max_nfev: int) -> FloatArray:  # fmt: skip
    """least_squares over a batched residual function, the Jacobian's columns evaluated in
    one call (:func:`forward_jacobian`)."""
    x0 = np.clip(x0, lo, hi)
    return least_squares(lambda p: fun_batch(p[None])[0], x0,
                         jac=lambda p: forward_jacobian(fun_batch, p, hi, FD_STEP),
                         bounds=(lo, hi), method="trf", max_nfev=max_nfev).x  # fmt: skip


def _initial_guess(problem: _Problem, pts: FloatArray, cum: FloatArray) -> FloatArray:
    """kappa from the polyline's turning per half segment around each node, tau's middle
    (z = 0), theta 0 (the caller tries turns about T0)."""
    s_nodes = problem.ds * np.arange(problem.n_seg + 1)
    half = 0.5 * problem.ds
    ahead = _polyline_at(pts, cum, s_nodes + half) - _polyline_at(pts, cum, s_nodes)
    behind = _polyline_at(pts, cum, s_nodes) - _polyline_at(pts, cum, s_nodes - half)
    ta = ahead / np.maximum(np.linalg.norm(ahead, axis=1, keepdims=True), 1e-12)
    tb = behind / np.maximum(np.linalg.norm(behind, axis=1, keepdims=True), 1e-12)
    turn = np.arccos(np.clip(np.sum(ta * tb, axis=1), -1.0, 1.0)) / half
    k = np.clip(turn[1:-1], problem.k_lo, problem.k_hi) / problem.k_scale
    return np.concatenate([[0.0], k, np.zeros(problem.n_inner), [0.0]])


def _measure(path: PipePath, pts: FloatArray, cum: FloatArray, t_end: FloatArray,
             evaluations: int) -> FitResult:  # fmt: skip
    """The fit's distances: path samples to the densely sampled polyline."""
    dense = _polyline_at(pts, cum, np.arange(0.0, cum[-1] + ERROR_SPACING_MM, ERROR_SPACING_MM))
    samples = path.sample(ERROR_SPACING_MM)
    dist, _ = cKDTree(dense).query(samples.xyz)
    end_t = samples.tangent[-1]
    angle = math.degrees(math.acos(float(np.clip(end_t @ t_end, -1.0, 1.0))))
    return FitResult(
        path=path,
        max_error_mm=float(dist.max()),
        rms_error_mm=float(np.sqrt(np.mean(dist**2))),
        end_offset_mm=float(np.linalg.norm(samples.xyz[-1] - pts[-1])),
        end_angle_deg=angle,
        evaluations=evaluations,
    )
