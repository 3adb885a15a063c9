"""The closure's unknowns and residuals: free tail nodes -> end pose, samples, penalties.

A :class:`Design` is the whole pipe as the closure sees it: route nodes ``0..e`` whose
last node ``e`` has κ = τ = 0 (the end of curvature) and a straight lead-out of length L
along the tangent there. Because both ends of the lead-out have κ = τ = 0, the zero-slope
Hermite profile (Eq. 17-18) is exactly zero on it: the lead-out is straight and only
translates the end point along the end tangent.

A :class:`TailProblem` frees the values (Δs, κ, τ) of the last ``m`` nodes before ``e``,
the length of the ramp to ``e``, L and optionally θ (Eq. 23). It evaluates a BATCH of
parameter vectors at once: the segments are chained with the batched integrator
(``advance_segments``, Eq. 12) over the batch, so a forward-difference Jacobian costs one
batched pass, not one pass per unknown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from fpro.geometry.fit import forward_jacobian
from fpro.geometry.frenet import advance_segments, integrate_profile, rotate_frame_about_tangent
from fpro.geometry.hermite import crossing_tau
from fpro.manufacturing.feasible import NodeLimits
from fpro.refine.config import ClosureConfig
from fpro.refine.protocols import DistanceField
from fpro.scene.field import distance_below

FloatArray = NDArray[np.float64]

#: Units of the normalised unknowns (so that all are O(1) for the trust region and the
#: finite differences): segment lengths in 10 mm, the lead-out in 100 mm, κ and τ in
#: 1/R (R the Eq. 11 radius), θ in radians.
DS_UNIT_MM = 10.0
LEAD_UNIT_MM = 100.0
#: Forward-difference step in normalised units (≈ sqrt of the residuals' relative rounding).
FD_STEP = 1e-7


@dataclass(frozen=True)
class Design:
    """Nodes ``0..e`` (node e: κ = τ = 0), straight lead-out length and start rotation θ."""

    s: FloatArray
    kappa: FloatArray
    tau: FloatArray
    lead_out: float
    theta: float

    def nodes(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Nodes of the whole pipe, port to port: the lead-out is the last segment."""
        return (np.append(self.s, self.s[-1] + self.lead_out),
                np.append(self.kappa, 0.0), np.append(self.tau, 0.0))

    def projected(self, limits: NodeLimits) -> Design:
        """The nearest design whose nodes satisfy the exact node bounds (Eq. 19-20)."""
        kappa, tau = limits.project(self.kappa, self.tau)
        kappa[0] = tau[0] = kappa[-1] = tau[-1] = 0.0
        return replace(self, kappa=kappa, tau=tau)


class TailProblem:
    """Least-squares residuals of one closure attempt (docs/refinement.md, "Residuals").

    Unknowns (normalised, see the module constants): the ``m + 1`` segment lengths ending
    at nodes ``e-m..e``, κ and τ of nodes ``e-m..e-1``, the lead-out length and, with
    ``free_theta``, θ. ``m`` is clipped to ``e - 1``: node 0 (the port) never moves and
    keeps κ = τ = 0; ``free_theta`` frees all nodes. ``collision_margin_mm`` overrides the
    configured margin (the driver retries with 0 when the margin alone blocks the closure).
    """

    def __init__(
        self,
        design: Design,
        n_free: int,
        free_theta: bool,
        start_position: FloatArray,
        start_frame: FloatArray,
        target_position: FloatArray,
        target_tangent: FloatArray,
        field: DistanceField,
        clearance_radius: float,
        limits: NodeLimits,
        config: ClosureConfig,
        collision_margin_mm: float | None = None,
        length_weight: float = 0.0,
    ) -> None:
        e = design.s.size - 1
        if e < 2:
            raise ValueError("a design needs at least one node between the port and node e")
        self.design = design
        self.free_theta = free_theta
        self.m = e - 1 if free_theta else max(1, min(n_free, e - 1))
        self.first = e - self.m
        self.start_position = np.asarray(start_position, dtype=np.float64)
        self.start_frame = np.asarray(start_frame, dtype=np.float64)
        self.target_position = np.asarray(target_position, dtype=np.float64)
        self.target_tangent = np.asarray(target_tangent, dtype=np.float64)
        self.field = field
        margin = config.collision_margin_mm if collision_margin_mm is None else collision_margin_mm
        self.required = float(clearance_radius) + margin
        self.limits = limits
        self.cfg = config
        #: > 0 adds sqrt(w L) to the residuals, L the freed length plus the lead-out (mm):
        #: the least-squares cost then grows by w per mm of pipe (whole-route shortening)
        self.length_weight = float(length_weight)
        self.pos_scale = config.position_tol_mm
        self.ang_scale = math.radians(config.angle_tol_deg)
        self.n_sub = max(1, math.ceil(float(self._longest().max()) / config.coarse_spacing_mm))
        # lead-out samples: a whole number of chunks of n_sub (one collision row per chunk)
        lead_samples = (design.lead_out + config.ds_max_mm) / config.coarse_spacing_mm
        self.n_lead = self.n_sub * max(1, math.ceil(lead_samples / self.n_sub))
        self._prefix_pose()
        self._bounds()
        self._cache: tuple[FloatArray, FloatArray] | None = None

    # ------------------------------------------------------------------ layout
    def _prefix_pose(self) -> None:
        """Pose at node ``first - 1``: the fixed part is integrated once per attempt."""
        d = self.design
        frame0 = rotate_frame_about_tangent(self.start_frame, d.theta)
        last_fixed = self.first - 1
        if last_fixed == 0:
            self.prefix_position, self.prefix_frame = self.start_position, frame0
            return
        _, xyz, frames, _, _ = integrate_profile(
            d.s[: last_fixed + 1], d.kappa[: last_fixed + 1], d.tau[: last_fixed + 1],
            self.start_position, frame0, self.cfg.coarse_spacing_mm, self.cfg.method)
        self.prefix_position, self.prefix_frame = xyz[-1], frames[-1]

    def _longest(self) -> FloatArray:
        """Upper bounds (mm) of the freed segments: ds_max, or a long route segment
        stretched by ds_stretch."""
        own = np.diff(self.design.s)[self.first - 1:]
        return np.maximum(self.cfg.ds_max_mm, self.cfg.ds_stretch * own)

    @property
    def n_vars(self) -> int:
        return 3 * self.m + 2 + int(self.free_theta)

    def _slices(self) -> tuple[slice, slice, slice, int, int]:
        m = self.m
        return slice(0, m + 1), slice(m + 1, 2 * m + 1), slice(2 * m + 1, 3 * m + 1), 3 * m + 1, \
            3 * m + 2

    def _bounds(self) -> None:
        cfg, lim = self.cfg, self.limits
        ds_sl, k_sl, t_sl, i_lead, i_theta = self._slices()
        lo = np.empty(self.n_vars)
        hi = np.empty(self.n_vars)
        lo[ds_sl], hi[ds_sl] = cfg.ds_min_mm / DS_UNIT_MM, self._longest() / DS_UNIT_MM
        lo[k_sl], hi[k_sl] = lim.kappa_min * lim.radius_mm, lim.kappa_max * lim.radius_mm
        lo[t_sl], hi[t_sl] = lim.tau_min * lim.radius_mm, lim.tau_max * lim.radius_mm
        lo[i_lead], hi[i_lead] = cfg.min_lead_out_mm / LEAD_UNIT_MM, np.inf
        if self.free_theta:
            lo[i_theta], hi[i_theta] = -np.inf, np.inf
        self.lower, self.upper = lo, hi

    def x0(self) -> FloatArray:
        """The current design as a (bounded) vector of unknowns."""
        d, f = self.design, self.first
        ds_sl, k_sl, t_sl, i_lead, i_theta = self._slices()
        x = np.empty(self.n_vars)
        x[ds_sl] = np.diff(d.s)[f - 1:] / DS_UNIT_MM
        x[k_sl] = d.kappa[f:-1] * self.limits.radius_mm
        x[t_sl] = d.tau[f:-1] * self.limits.radius_mm
        x[i_lead] = d.lead_out / LEAD_UNIT_MM
        if self.free_theta:
            x[i_theta] = d.theta
        return np.clip(x, self.lower, self.upper)

    def design_at(self, x: FloatArray) -> Design:
        """The design described by the unknowns ``x``."""
        d, f, r = self.design, self.first, self.limits.radius_mm
        ds_sl, k_sl, t_sl, i_lead, i_theta = self._slices()
        s = np.concatenate([d.s[:f], d.s[f - 1] + np.cumsum(x[ds_sl] * DS_UNIT_MM)])
        kappa = np.concatenate([d.kappa[:f], x[k_sl] / r, [0.0]])
        tau = np.concatenate([d.tau[:f], x[t_sl] / r, [0.0]])
        theta = float(x[i_theta]) if self.free_theta else d.theta
        return Design(s, kappa, tau, float(x[i_lead] * LEAD_UNIT_MM), theta)

    # --------------------------------------------------------------- residuals
    def end_pose(self, X: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Chain the free segments for a batch ``X (B, n)``: (end (B,3), T (B,3), points)."""
        rows = X.shape[0]
        ds_sl, k_sl, t_sl, i_lead, i_theta = self._slices()
        r = self.limits.radius_mm
        ds = X[:, ds_sl] * DS_UNIT_MM
        kappa = np.concatenate([X[:, k_sl] / r, np.zeros((rows, 1))], axis=1)
        tau = np.concatenate([X[:, t_sl] / r, np.zeros((rows, 1))], axis=1)
        lead = X[:, i_lead] * LEAD_UNIT_MM
        if self.free_theta:
            frame = rotate_frame_about_tangent(self.start_frame, X[:, i_theta])
        else:
            frame = np.broadcast_to(self.prefix_frame, (rows, 3, 3))
        pos = np.broadcast_to(self.prefix_position, (rows, 3))
        k_prev = np.full(rows, self.design.kappa[self.first - 1])
        t_prev = np.full(rows, self.design.tau[self.first - 1])
        chunks = []
        for j in range(self.m + 1):  # loop over segments; the batch is vectorised
            seg = advance_segments(pos, frame, k_prev, kappa[:, j], t_prev, tau[:, j], ds[:, j],
                                   self.n_sub, self.cfg.method)
            chunks.append(seg.points[:, 1:])
            pos, frame, k_prev, t_prev = seg.position, seg.frame, kappa[:, j], tau[:, j]
        tangent = frame[:, 0]
        frac = np.arange(1, self.n_lead + 1) / self.n_lead
        chunks.append(pos[:, None] + (lead[:, None] * frac)[..., None] * tangent[:, None])
        end = pos + lead[:, None] * tangent
        return end, tangent, np.concatenate(chunks, axis=1)

    def residuals(self, X: FloatArray) -> FloatArray:
        """Residual rows (B, n_res) for a batch of unknowns (docs/refinement.md)."""
        end, tangent, points = self.end_pose(X)
        rows, n_pts = points.shape[:2]
        dist = np.asarray(distance_below(self.field, points.reshape(-1, 3), self.required),
                          dtype=np.float64).reshape(rows, n_pts)  # fmt: skip
        # one row per chunk of n_sub samples (a segment, or a piece of the lead-out):
        # sqrt of the chunk's sum of squared hinges keeps the cost identical with far
        # fewer rows (the trust-region SVD dominates otherwise)
        hinge = np.maximum(0.0, self.required - dist).reshape(rows, -1, self.n_sub)
        collision = np.sqrt(np.sum(hinge * hinge, axis=2))
        _, k_sl, t_sl, _, _ = self._slices()
        rho = 1.0 + self.cfg.radius_margin  # Eq. 19 with R_min (1 + margin)
        kr, tr = X[:, k_sl] * rho, X[:, t_sl] * rho
        eq19 = kr * kr + tr * tr - np.abs(kr)  # <= 0 inside the disk (docs/equations.md, Eq. 19)
        blocks = [
            (end - self.target_position) / self.pos_scale,
            (tangent - self.target_tangent) / self.ang_scale,
            self.cfg.collision_weight / self.pos_scale * collision,
            self.cfg.manufacturing_weight * np.maximum(0.0, eq19),
            *(self.cfg.manufacturing_weight * np.maximum(0.0, -side)
              for side in self.cone_sides(kr, tr)),
        ]
        if self.limits.reversal:
            blocks.append(self.cfg.manufacturing_weight * self.crossings(X))
        if self.length_weight > 0.0:
            ds_sl, _, _, i_lead, _ = self._slices()
            length = X[:, ds_sl].sum(axis=1) * DS_UNIT_MM + X[:, i_lead] * LEAD_UNIT_MM
            blocks.append(np.sqrt(self.length_weight * np.maximum(length, 0.0))[:, None])
        return np.concatenate(blocks, axis=1)

    def cone_sides(self, kr: FloatArray, tr: FloatArray) -> tuple[FloatArray, FloatArray]:
        """ratio·|κ| ∓ τ of scaled node values, both >= 0 inside the torsion cone of
        :class:`~fpro.manufacturing.feasible.NodeLimits` (ratio less the relative radius margin)."""
        ratio = min(self.limits.torsion_ratio, 1e6) * (1.0 - self.cfg.radius_margin)
        reach = ratio * np.abs(kr)
        return reach - tr, reach + tr

    def crossings(self, X: FloatArray) -> FloatArray:
        """τ·R where the freed segments' κ changes sign (B, m + 1): 0 when allowed
        (:func:`fpro.geometry.hermite.crossing_tau`)."""
        _, k_sl, t_sl, _, _ = self._slices()
        rows = X.shape[0]
        first = np.full((rows, 1), self.design.kappa[self.first - 1] * self.limits.radius_mm)
        first_t = np.full((rows, 1), self.design.tau[self.first - 1] * self.limits.radius_mm)
        k = np.concatenate([first, X[:, k_sl], np.zeros((rows, 1))], axis=1)
        tt = np.concatenate([first_t, X[:, t_sl], np.zeros((rows, 1))], axis=1)
        return crossing_tau(k[:, :-1], tt[:, :-1], k[:, 1:], tt[:, 1:])

    def collision_active(self, f: FloatArray) -> bool:
        """Whether any collision penalty is active in the residual vector ``f``."""
        reversal_rows = self.m + 1 if self.limits.reversal else 0
        end = f.size - self.m - reversal_rows - int(self.length_weight > 0.0)
        return bool(np.any(f[6:end] > 0.0))

    def fun(self, x: FloatArray) -> FloatArray:
        """Residual vector at ``x`` (cached for the Jacobian at the same point)."""
        f = self.residuals(x[None])[0]
        self._cache = (x.copy(), f)
        return f

    def jac(self, x: FloatArray) -> FloatArray:
        """Forward-difference Jacobian in ONE batched evaluation (steps stay inside bounds)."""
        cached = self._cache is not None and np.array_equal(self._cache[0], x)
        f0 = self._cache[1] if cached else None  # type: ignore[index]
        return forward_jacobian(self.residuals, x, self.upper, FD_STEP, f0)
