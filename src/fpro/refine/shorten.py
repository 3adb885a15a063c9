"""Whole-route optimisation for length: a nonlinear program solved by SLSQP.

From a pipe that already closes on its port, every node's segment length, κ and τ, the
lead-out and θ (Eq. 23) are free (the layout of :class:`fpro.refine.tail.TailProblem`
with ``free_theta``), and the program is

    minimise   PL = Σ Δs + L
    subject to r(s_end) + L T(s_end) = r_tar,     (T(s_end) − T_tar) ⟂ T_tar = 0   (Eq. 14)
               softmin_i d(p) ≥ r_pipe + margin   per segment, over its samples p every
                                                  2 mm (a segment already nearer at the
                                                  start keeps its own distance, ≥ r_pipe)
               κ_i/R − κ_i² − τ_i² ≥ 0            at every node (Eq. 19; R with the die bound)
               node boxes (Eq. 20), ds_min ≤ Δs
               and, for a pipe whose die would chatter, the die-tilt rows of
               :class:`DieTilt` (no die axis swings down and up within the die's window)

``scipy.optimize.minimize(method="SLSQP")`` keeps the closure an equality while it
shortens, instead of trading length against end error as a penalty does. The constraint
Jacobian is a forward difference in ONE batched pass of the integrator (one row per
unknown, :func:`fpro.geometry.fit.forward_jacobian`). The strict fine verification of
:mod:`fpro.refine.verify` decides each result (docs/refinement.md).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import maximum_filter1d, minimum_filter1d
from scipy.optimize import minimize

from fpro.geometry.fit import forward_jacobian
from fpro.geometry.hermite import hermite_basis, lerp
from fpro.manufacturing.feasible import NodeLimits
from fpro.manufacturing.params import MachineParams
from fpro.refine.config import ClosureConfig
from fpro.refine.protocols import DistanceField
from fpro.refine.tail import DS_UNIT_MM, FD_STEP, LEAD_UNIT_MM, Design, TailProblem
from fpro.scene.field import distance_below

FloatArray = NDArray[np.float64]

#: Objective unit: PL in metres keeps the objective's gradient O(0.01..0.1) per unknown,
#: of the order of the constraints' (SLSQP's line search is scale-sensitive).
LENGTH_UNIT_MM = 1000.0
#: Sample spacing of the clearance constraints, mm: finer than the closure's 5 mm, as a
#: pipe shortened against an obstacle touches it between coarse samples (the rows stay
#: one per segment, so SLSQP's cost does not grow with it).
SAMPLE_SPACING_MM = 2.0
#: Sharpness of the soft minimum over a segment's samples, 1/mm (it lies at most
#: ln(n_sub) / SOFTMIN_PER_MM below the true minimum: conservative).
SOFTMIN_PER_MM = 10.0
#: Largest |τ R| allowed where a reversed bend changes sign (as inequalities: SLSQP
#: fails on the all-zero equality rows of segments that keep their sign).
CROSSING_TOL = 1e-9
#: Scaled curvature κR below which the die sees a straight tube (the mapping's
#: ``DIE_STRAIGHT_KAPPA`` of 1e-9 per mm, at R = 100 mm).
STRAIGHT_KR = 1e-7
#: Spacing of the die-tilt samples, mm, and the length of tube each die-tilt row covers.
TILT_SPACING_MM = 2.0
TILT_ROW_MM = 20.0


@dataclass(frozen=True)
class DieTilt:
    """Inequality rows that keep the die axes (Eq. 8-9) from swinging back and forth
    within the die's window (the chatter of docs/manufacturing.md).

    Between two nodes the zero-slope Hermite profile (Eq. 17-18) moves (κ, τ) along the
    straight chord joining them, and with the paper's helix form 1/R0 = (κ² + τ²)/κ is
    quasi-convex: between two nodes on the Eq. 19 boundary, where routes shortened for
    length sit, the tilt α_A dips and rises again; a torsion that changes sign turns the
    die about the feed axis (φ_z) back and forth. A valley and a peak within one window
    are three turning points there: a chattering axis. On samples every
    ``TILT_SPACING_MM`` of the axes X, Y (U_y sin φ_z, U_y cos φ_z) and A, B
    (-α_A cos φ_z, α_A sin φ_z), each sample's valley depth and peak height (below and
    above the extremes over two windows before it and one after) are taken; a valley
    and a peak within one window may not both exceed ``swing_deg`` (A, B) or
    ``swing_mm`` (X, Y): one row per ``TILT_ROW_MM`` of tube."""

    ratio: float  #: k·A0 / R, R the node limits' radius (κ, τ are scaled by 1/R)
    radius_mm: float  #: that R
    die_mm: float  #: k·A0, mm (U_y = k·A0 tan(α_A / 2), docs/manufacturing.md)
    helix: bool  #: the paper's helix radius form (else the bending radius 1/κ)
    window_mm: float  #: the chatter check's window (k·A0 by default)
    length_mm: float  #: the longest pipe the rows cover (beyond it, no rows)
    swing_deg: float = 1.0  #: half the check's 2 deg
    swing_mm: float = 0.5  #: half the check's 1 mm

    def tilt(self, kr: FloatArray, tr: FloatArray) -> FloatArray:
        """α_A in radians of scaled node values (any shape); a reversed bend (κ < 0)
        tilts the die the other way, as the mapping does."""
        k = np.abs(kr)
        straight = k < STRAIGHT_KR
        inverse = (k * k + tr * tr) / np.where(straight, 1.0, k) if self.helix else k
        inverse = np.where(straight, 0.0, inverse)
        return np.where(kr < 0.0, -1.0, 1.0) * np.arcsin(np.clip(self.ratio * inverse, 0.0, 1.0))

    def axes(self, s_nodes: FloatArray, kr: FloatArray, tr: FloatArray) -> list[FloatArray]:
        """X, Y (mm) and A, B (deg), each (B, G), at s = 0, TILT_SPACING_MM, ... of node
        sequences (B, n), port to port (beyond the last node the profile keeps its value
        there)."""
        grid = np.arange(0.0, self.length_mm, TILT_SPACING_MM)
        rows, n = kr.shape
        idx = np.stack([np.searchsorted(s_nodes[b], grid, side="right") for b in range(rows)])
        idx = np.clip(idx - 1, 0, n - 2)
        s0, s1 = (np.take_along_axis(s_nodes, i, axis=1) for i in (idx, idx + 1))
        h = hermite_basis(np.clip((grid - s0) / np.maximum(s1 - s0, 1e-12), 0.0, 1.0))

        def blend(v: FloatArray) -> FloatArray:
            return lerp(np.take_along_axis(v, idx, axis=1),
                        np.take_along_axis(v, idx + 1, axis=1), h)  # fmt: skip

        k, t = blend(kr), blend(tr)
        alpha = self.tilt(k, t)
        phi = np.cumsum(t, axis=1) * (TILT_SPACING_MM / self.radius_mm)  # Eq. 8-9: Σ τ d
        offset = self.die_mm * np.tan(0.5 * alpha)
        cos, sin = np.cos(phi), np.sin(phi)
        return [offset * sin, offset * cos, -np.degrees(alpha) * cos, np.degrees(alpha) * sin]

    def rows(self, s_nodes: FloatArray, kr: FloatArray, tr: FloatArray) -> FloatArray:
        """(B, rows) of node sequences (B, n) port to port, >= 0 when met."""
        ahead = max(1, round(self.window_mm / TILT_SPACING_MM))

        def behind(fn: Callable[..., FloatArray], q: FloatArray) -> FloatArray:
            """fn over [i - 2 window, i]: the swing into a turning point may start
            well before the window of the next two."""
            size = 2 * ahead + 1
            return fn(q, size=size, axis=1, origin=(size - 1) // 2, mode="nearest")

        def after(fn: Callable[..., FloatArray], q: FloatArray) -> FloatArray:
            """fn over [i, i + window]."""
            size = ahead + 1
            return fn(q, size=size, axis=1, origin=-(size // 2), mode="nearest")

        worst = None
        for q, limit in zip(self.axes(s_nodes, kr, tr),
                            (self.swing_mm, self.swing_mm, self.swing_deg, self.swing_deg),
                            strict=True):  # fmt: skip
            valley = np.minimum(behind(maximum_filter1d, q), after(maximum_filter1d, q)) - q
            peak = q - np.maximum(behind(minimum_filter1d, q), after(minimum_filter1d, q))
            # a turning point and the opposite one within a window after it
            swing = np.maximum(np.minimum(valley, after(maximum_filter1d, peak)),
                               np.minimum(peak, after(maximum_filter1d, valley))) / limit
            worst = swing if worst is None else np.maximum(worst, swing)
        assert worst is not None
        per_row = max(1, round(TILT_ROW_MM / TILT_SPACING_MM))
        worst = np.pad(worst, ((0, 0), (0, (-worst.shape[1]) % per_row)))
        return 1.0 - worst.reshape(worst.shape[0], -1, per_row).max(axis=2)

    @classmethod
    def of_machine(cls, machine: MachineParams, limits: NodeLimits,
                   length_mm: float) -> DieTilt:  # fmt: skip
        """The rows for ``machine``'s die on nodes scaled by ``limits.radius_mm``, for
        pipes up to ``length_mm`` long."""
        die = machine.k * machine.A0_mm
        window = machine.axes.chatter.window_mm or die
        return cls(die / limits.radius_mm, limits.radius_mm, die,
                   machine.radius_form == "helix", window, length_mm)


@dataclass(frozen=True)
class LengthProgram:
    """The program of the module docstring around one :class:`TailProblem` (all nodes
    free): objective, constraints and their Jacobians on normalised unknowns."""

    problem: TailProblem
    clearance_mm: float  #: the required field distance at every coarse sample
    margin_mm: float  #: the part of it beyond the pipe's radius
    die: DieTilt | None = None  #: rows against die chatter, or none

    @classmethod
    def around(cls, design: Design, start_position: FloatArray, start_frame: FloatArray,
               target_position: FloatArray, target_tangent: FloatArray,
               field: DistanceField, clearance_radius: float, limits: NodeLimits,
               config: ClosureConfig, margin_mm: float,
               die: DieTilt | None = None) -> LengthProgram:  # fmt: skip
        fine = config.model_copy(update={"coarse_spacing_mm": SAMPLE_SPACING_MM})
        problem = TailProblem(design, design.s.size, True, start_position, start_frame,
                              target_position, target_tangent, field, clearance_radius,
                              limits, fine, collision_margin_mm=margin_mm)  # fmt: skip
        return cls(problem, problem.required, margin_mm, die)

    # ----------------------------------------------------------------- objective
    def length_weights(self) -> FloatArray:
        """d PL / d x (the objective is linear in the normalised unknowns)."""
        p = self.problem
        ds_sl, _, _, i_lead, _ = p._slices()
        g = np.zeros(p.n_vars)
        g[ds_sl] = DS_UNIT_MM / LENGTH_UNIT_MM
        g[i_lead] = LEAD_UNIT_MM / LENGTH_UNIT_MM
        return g

    # --------------------------------------------------------------- constraints
    def _basis(self) -> FloatArray:
        """Two unit vectors perpendicular to T_tar: the end tangent's error directions."""
        t = self.problem.target_tangent
        a = np.zeros(3)
        a[int(np.argmin(np.abs(t)))] = 1.0
        u = np.cross(t, a)
        u /= np.linalg.norm(u)
        return np.stack([u, np.cross(t, u)])

    def nearest(self, points: FloatArray) -> FloatArray:
        """Soft-minimum field distance of every chunk of ``n_sub`` coarse samples (a
        segment or a piece of the lead-out) of a batch of sample rows (B, n_pts, 3) ->
        (B, n_chunks): one constraint per chunk, as SLSQP's subproblem grows with the
        rows (0.1 s per iteration with one row per sample on a 1.5 m pipe)."""
        p = self.problem
        # exact only near the required clearance: a chunk whose samples all lie farther has
        # a slack constraint, which the grid's value (within a voxel) leaves slack
        below = self.clearance_mm + 1.0
        dist = np.asarray(distance_below(p.field, points.reshape(-1, 3), below),
                          dtype=np.float64).reshape(points.shape[0], -1, p.n_sub)  # fmt: skip
        low = dist.min(axis=2, keepdims=True)
        soft = np.log(np.exp(-SOFTMIN_PER_MM * (dist - low)).sum(axis=2)) / SOFTMIN_PER_MM
        return low[..., 0] - soft

    def rows(self, X: FloatArray, required: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(equality rows (B, 5), inequality rows (B, n_ineq)) for a batch of unknowns;
        ``required`` (n_chunks,) is the field distance each chunk must keep."""
        p = self.problem
        end, tangent, points = p.end_pose(X)
        cfg = p.cfg
        eq = np.concatenate([(end - p.target_position) / cfg.position_tol_mm,
                             tangent @ self._basis().T / np.radians(cfg.angle_tol_deg)], axis=1)
        ds_sl, k_sl, t_sl, _, _ = p._slices()
        rho = 1.0 + cfg.radius_margin
        kr, tr = X[:, k_sl] * rho, X[:, t_sl] * rho
        eq19 = np.abs(kr) - kr * kr - tr * tr  # >= 0 inside the disk of Eq. 19 (1/R^2)
        clear = (self.nearest(points) - required) / cfg.position_tol_mm
        forward = tangent @ p.target_tangent  # the tangent basis cannot tell T from -T
        blocks = [clear, eq19, *p.cone_sides(kr, tr), forward[:, None]]
        if p.limits.reversal:  # |tau| <= tol where kappa changes sign (hermite.crossing_tau)
            cross = p.crossings(X) / CROSSING_TOL
            blocks += [1.0 - cross, 1.0 + cross]
        if self.die is not None:  # node 0 and the end of curvature have κ = τ = 0
            ends = np.zeros((X.shape[0], 1))
            s_nodes = np.concatenate([ends, np.cumsum(X[:, ds_sl], axis=1) * DS_UNIT_MM], axis=1)
            blocks.append(self.die.rows(s_nodes,
                                        np.concatenate([ends, X[:, k_sl], ends], axis=1),
                                        np.concatenate([ends, X[:, t_sl], ends], axis=1)))
        return eq, np.concatenate(blocks, axis=1)

    def solve(self, x0: FloatArray, max_iterations: int) -> tuple[FloatArray, int]:
        """SLSQP from ``x0`` for at most ``max_iterations`` iterations; the unknowns where
        it stopped (the last accepted iterate unless it converged) and its iteration
        count."""
        n_eq = 5
        upper = self.problem.upper
        values: dict[bytes, FloatArray] = {}
        jacobians: dict[bytes, FloatArray] = {}

        # a chunk nearer than radius + margin at the start keeps its own distance (never
        # less than radius + the safety margin of the fine check): the start, a closed and
        # verified pipe, is then feasible up to the soft minimum's bias, and SLSQP never
        # hunts for feasibility
        start_points = self.problem.end_pose(np.asarray(x0)[None])[2]
        least = self.problem.required - self.margin_mm + self.problem.cfg.safety_margin_mm
        required = np.clip(self.nearest(start_points)[0], least, self.clearance_mm)

        def both(X: FloatArray) -> FloatArray:
            eq, ineq = self.rows(X, required)
            return np.concatenate([eq, ineq], axis=1)

        def value(x: FloatArray) -> FloatArray:  # line-search points need no Jacobian
            key = x.tobytes()
            if key not in values:
                values.clear()
                values[key] = both(x[None])[0]
            return values[key]

        def jacobian(x: FloatArray) -> FloatArray:
            key = x.tobytes()
            if key not in jacobians:
                jacobians.clear()
                jacobians[key] = forward_jacobian(both, x, upper, FD_STEP, value(x))
            return jacobians[key]

        weights = self.length_weights()
        bounds = list(zip(self.problem.lower, upper, strict=True))
        iterate = [np.asarray(x0, dtype=np.float64), 0]

        def keep(x: FloatArray) -> None:  # the last accepted iterate
            iterate[0], iterate[1] = np.array(x, dtype=np.float64), iterate[1] + 1

        res = minimize(
            lambda x: float(weights @ x), x0, jac=lambda x: weights, method="SLSQP",
            bounds=bounds, callback=keep,
            constraints=[
                {"type": "eq", "fun": lambda x: value(x)[:n_eq],
                 "jac": lambda x: jacobian(x)[:n_eq]},
                {"type": "ineq", "fun": lambda x: value(x)[n_eq:],
                 "jac": lambda x: jacobian(x)[n_eq:]},
            ],
            options={"maxiter": max_iterations, "ftol": 1e-7},
        )  # fmt: skip
        if res.success:
            return np.asarray(res.x, dtype=np.float64), int(res.nit)
        return iterate[0], int(iterate[1])  # type: ignore[return-value]
