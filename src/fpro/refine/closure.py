"""Exact port closure: a boundary-value refinement of a routed pipe (Eq. 14-15).

The paper completes a route by a straight extension once ``l_align < eps_final``, which
misses the port by the lateral offset and leaves a curvature jump (docs/equations.md,
Eq. 14-15 and 36). Here the
route's tail is solved as a BVP instead: see docs/refinement.md for the method, the
residuals and the staged widening; :mod:`fpro.refine.verify` decides ``closed``.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import OptimizeResult, least_squares

from fpro.blas import single_threaded_blas
from fpro.errors import InputError
from fpro.geometry.frenet import integrate_profile
from fpro.geometry.path import PipePath
from fpro.manufacturing.feasible import NodeLimits
from fpro.manufacturing.params import BendLimits, MachineParams
from fpro.refine.config import ClosureConfig
from fpro.refine.protocols import DistanceField
from fpro.refine.shorten import DieTilt, LengthProgram
from fpro.refine.tail import Design, TailProblem
from fpro.refine.verify import Check, verify

if TYPE_CHECKING:
    from fpro.scene import PipeTask

FloatArray = NDArray[np.float64]

#: The optimiser stops early once the end residuals are below this fraction of the
#: tolerances and no penalty is active (the fine verification still decides).
_EARLY_STOP_FRACTION = 1e-3
#: Margin (mm beyond the pipe radius at the coarse samples) of the retry when the fine
#: check finds a collision between coarse samples that the optimiser saw clear.
WIDE_MARGIN_MM = 2.0
#: Attempts (least-squares runs) per stage of freed nodes, margins retried included.
MAX_ATTEMPTS_PER_STAGE = 5
#: Up to this many unknowns the trust-region step uses the dense SVD ("exact", fewer
#: iterations); above it "lsmr" (matrix-vector products only), as larger SVDs cost far
#: more (docs/benchmarks.md, "One BLAS thread in the optimisers").
_EXACT_SOLVER_MAX_VARS = 32


@dataclass(frozen=True)
class ClosureResult:
    """The refined pipe, port to port, and what the strict verification measured.

    ``closed`` is True only when every requirement holds on the fine sampling; otherwise
    ``path`` is the best candidate found and ``message`` names what it breaks.
    """

    path: PipePath
    closed: bool
    end_position_error_mm: float
    end_angle_error_deg: float
    min_clearance_mm: float
    mvr_percent: float
    iterations: int
    message: str
    lead_out_mm: float

    def metrics(self) -> dict[str, Any]:
        """The closure's entries of a route's ``metrics.json``."""
        return {
            "pl_mm": self.path.length,
            "closed": self.closed,
            "end_position_error_mm": self.end_position_error_mm,
            "end_angle_error_deg": self.end_angle_error_deg,
            "min_clearance_mm": self.min_clearance_mm,
            "collision_free": self.min_clearance_mm >= 0.0,
            "mvr_percent": self.mvr_percent,
            "lead_out_mm": self.lead_out_mm,
            "closure_iterations": self.iterations,
        }


@dataclass(frozen=True)
class _Judge:
    """What the strict verification needs: the port, the scene, the limits."""

    target: FloatArray
    target_tangent: FloatArray
    field: DistanceField
    clearance_radius: float
    limits: BendLimits
    node_limits: NodeLimits
    machine: MachineParams | None
    config: ClosureConfig

    def candidate(self, design: Design, like: PipePath) -> tuple[PipePath, Check]:
        """``design`` as a pipe with ``like``'s start pose, diameter and name, checked."""
        s, kappa, tau = design.nodes()
        cand = PipePath(s, kappa, tau, like.start, like.diameter, like.name, design.theta)
        return cand, verify(cand, self.target, self.target_tangent, self.field,
                            self.clearance_radius, self.limits, self.node_limits,
                            self.machine, self.config)  # fmt: skip


def _closed_result(path: PipePath, check: Check, iterations: int,
                   lead_out_mm: float) -> ClosureResult:  # fmt: skip
    """A result that the strict check ``check`` closed."""
    return ClosureResult(
        path=path, closed=True, end_position_error_mm=check.end_position_error_mm,
        end_angle_error_deg=check.end_angle_error_deg,
        min_clearance_mm=check.min_clearance_mm, mvr_percent=check.mvr_percent,
        iterations=iterations, message="closed", lead_out_mm=lead_out_mm)


def _ends_closed(check: Check, config: ClosureConfig) -> bool:
    """Whether ``check``'s end position and tangent are within the tolerances."""
    return (check.end_position_error_mm <= config.position_tol_mm
            and check.end_angle_error_deg <= config.angle_tol_deg)


def _vector(value: ArrayLike, name: str) -> FloatArray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise InputError("must be 3 finite numbers", field=name, value=np.asarray(value).tolist())
    return arr


def _initial_design(path: PipePath, target: FloatArray, config: ClosureConfig) -> Design:
    """The route as a :class:`Design`: trailing straight segments become the lead-out,
    a node with κ = τ = 0 ends the curvature (appended unless the route ends straight)."""
    s, kappa, tau = (np.array(a, dtype=np.float64) for a in path.nodes)
    if kappa[0] != 0.0 or tau[0] != 0.0:
        raise InputError("the route must start straight (kappa = tau = 0 at the port)",
                         field="nodes[0]", value=(float(kappa[0]), float(tau[0])))
    keep = _spaced_nodes(s, config.ds_min_mm)
    s, kappa, tau = s[keep], kappa[keep], tau[keep]
    zero = (kappa == 0.0) & (tau == 0.0)
    last = s.size - 1
    while last >= 1 and zero[last] and zero[last - 1]:
        last -= 1
    lead_out = float(s[-1] - s[last])
    s, kappa, tau = s[: last + 1], kappa[: last + 1], tau[: last + 1]
    if last == 0 or not zero[last]:  # append the end of curvature
        s, kappa, tau = (np.append(s, s[-1] + config.ramp_guess_mm), np.append(kappa, 0.0),
                         np.append(tau, 0.0))
    if s.size < 3:  # one free node at least between the port and the end of curvature
        s = np.array([0.0, 0.5 * s[-1], s[-1]])
        kappa, tau = np.zeros(3), np.zeros(3)
    if lead_out < config.min_lead_out_mm:  # aim the lead-out at the port
        _, xyz, frames, _, _ = integrate_profile(s, kappa, tau, path.start.position,
                                                 path.start_frame, config.coarse_spacing_mm,
                                                 config.method)
        lead_out = float((target - xyz[-1]) @ frames[-1, 0])
    return Design(s, kappa, tau, max(lead_out, config.min_lead_out_mm), path.theta)


def _spaced_nodes(s: FloatArray, ds_min: float) -> FloatArray:
    """Indices of the nodes kept so that no segment is shorter than ``ds_min`` (the
    closure's bound): a policy that slows down near the port takes 1 mm steps, which the
    bound would otherwise stretch. Node 0 and the last node are always kept."""
    keep = [0]
    for i in range(1, s.size):
        if s[i] - s[keep[-1]] >= ds_min:
            keep.append(i)
    if keep[-1] != s.size - 1:  # the last node is too near the last kept one: it wins
        if len(keep) > 1:
            keep[-1] = s.size - 1
        else:
            keep.append(s.size - 1)
    return np.asarray(keep)


def _stages(e: int, config: ClosureConfig) -> list[tuple[int, bool]]:
    """(free nodes, free θ) per attempt: the configured counts clipped to e - 1, widened."""
    stages: list[tuple[int, bool]] = []
    for m in config.free_node_stages:
        stage = (min(m, e - 1), False)
        if stage not in stages:
            stages.append(stage)
    if config.free_all_final:
        stages.append((e - 1, True))
    return stages


def _early_stop() -> Any:
    """least_squares callback: stop once the closure residuals are negligible."""
    n_end = 6  # end position (3) and tangent (3) rows; penalties follow

    def callback(intermediate_result: OptimizeResult) -> None:
        f = intermediate_result.fun
        if (np.max(np.abs(f[:n_end])) < _EARLY_STOP_FRACTION
                and not np.any(f[n_end:] > 0.0)):
            raise StopIteration

    return callback


@single_threaded_blas
def close_route(
    path: PipePath,
    target_position: ArrayLike,
    target_direction_out: ArrayLike,
    field: DistanceField,
    limits: BendLimits,
    *,
    clearance_radius: float,
    machine: MachineParams | None,
    config: ClosureConfig | None = None,
) -> ClosureResult:
    """Refine a routed pipe so that it ends exactly in the target port (docs/refinement.md).

    ``path``: the route from the start port (κ = τ = 0 at node 0; its start pose is kept).
    ``target_direction_out`` points out of the target part into free space, so the pipe
    must END with tangent ``T_tar = -target_direction_out`` (Eq. 14). ``clearance_radius``
    is the pipe's collision radius (diameter/2 + clearance). ``machine`` is required: the
    die bound k·A0/R ≤ 1 of that machine joins Eq. (11) (pass the scene's
    ``scene.manufacturing.machine``); ``machine=None`` explicitly means no die bound, for a
    path with no machine (geometry-only tests). Never raises for an unclosable route: the
    best candidate comes back with ``closed = False`` and its measured errors.
    """
    config = config or ClosureConfig()
    target = _vector(target_position, "target_position")
    direction = _vector(target_direction_out, "target_direction_out")
    norm = float(np.linalg.norm(direction))
    if norm < 1e-12:
        raise InputError("must not be zero length", field="target_direction_out",
                         value=direction.tolist())
    target_tangent = -direction / norm
    if not (math.isfinite(clearance_radius) and clearance_radius > 0.0):
        raise InputError("must be finite and > 0", field="clearance_radius",
                         value=clearance_radius)
    node_limits = NodeLimits.from_limits(limits, machine)

    judge = _Judge(target, target_tangent, field, clearance_radius, limits, node_limits,
                   machine, config)

    def candidate(design: Design) -> tuple[PipePath, Check]:
        return judge.candidate(design, path)

    design = _initial_design(path, target, config)
    best_design = design.projected(node_limits)
    best_path, best = candidate(best_design)
    iterations = 0
    for n_free, free_theta in _stages(best_design.s.size - 1, config):
        margins, tried = [config.collision_margin_mm], set()
        attempts = 0
        while margins and not best.closed and attempts < MAX_ATTEMPTS_PER_STAGE:
            margin = margins.pop()
            tried.add(margin)
            attempts += 1
            problem = TailProblem(best_design, n_free, free_theta, path.start.position,
                                  path.start.frame, target, target_tangent, field,
                                  clearance_radius, node_limits, config, margin)
            solver = "exact" if problem.n_vars <= _EXACT_SOLVER_MAX_VARS else "lsmr"
            res = least_squares(
                problem.fun, problem.x0(), jac=problem.jac,
                bounds=(problem.lower, problem.upper), method="trf", x_scale=1.0,
                tr_solver=solver, ftol=1e-12, xtol=1e-12, gtol=1e-12,
                max_nfev=config.final_max_evaluations if free_theta else config.max_evaluations,
                callback=_early_stop())
            iterations += int(res.njev or 0)
            design = problem.design_at(res.x).projected(node_limits)
            cand_path, check = candidate(design)
            improved = check.score < best.score
            if improved:
                best_design, best_path, best = design, cand_path, check
            blocked = problem.collision_active(res.fun)
            if check.closed:
                continue
            least = config.safety_margin_mm
            ends_closed = _ends_closed(check, config)
            if improved and ends_closed:
                tried.clear()  # a new start: the margins tried before began elsewhere
            if margin > least and blocked and least not in tried:
                margins.append(least)  # the margin alone may block: retry with the least
            elif ends_closed and check.min_clearance_mm < least:
                # on the port but too near an obstacle between the coarse samples:
                # start again from here keeping further away by the deficit
                wider = round(margin + least - check.min_clearance_mm + least, 3)
                if wider not in tried:
                    margins.append(wider)
            elif check.min_clearance_mm < 0.0 and not blocked and WIDE_MARGIN_MM not in tried:
                # clear at the coarse samples, not between them: keep further away
                margins.append(WIDE_MARGIN_MM)
        if best.closed:
            break
    message = "closed" if best.closed else "not closed: " + "; ".join(best.problems)
    return ClosureResult(
        path=best_path, closed=best.closed,
        end_position_error_mm=best.end_position_error_mm,
        end_angle_error_deg=best.end_angle_error_deg,
        min_clearance_mm=best.min_clearance_mm, mvr_percent=best.mvr_percent,
        iterations=iterations, message=message, lead_out_mm=best_design.lead_out)


def close_task(
    path: PipePath,
    task: PipeTask,
    field: DistanceField,
    limits: BendLimits,
    *,
    machine: MachineParams | None,
    config: ClosureConfig | None = None,
) -> ClosureResult:
    """:func:`close_route` for a scene task: its target port and collision radius.

    ``machine`` is required: the scene's ``scene.manufacturing.machine`` adds the die bound
    k·A0/R ≤ 1; ``machine=None`` explicitly means no die bound (a path with no machine,
    e.g. geometry-only tests)."""
    return close_route(path, task.target.position, task.target.direction, field, limits,
                       clearance_radius=task.radius, config=config, machine=machine)


#: Length weights of the shortening passes (cost per mm of pipe, in units of a squared
#: position tolerance): each pass trades length against the end residuals, a polish
#: without it restores the exact closure, and the pipe is kept only if it still closes.
SHORTEN_WEIGHTS = (0.5, 0.1)


@single_threaded_blas
def shorten_route(
    closed: ClosureResult,
    target_position: ArrayLike,
    target_direction_out: ArrayLike,
    field: DistanceField,
    limits: BendLimits,
    *,
    clearance_radius: float,
    machine: MachineParams | None,
    config: ClosureConfig | None = None,
    weights: tuple[float, ...] = SHORTEN_WEIGHTS,
) -> ClosureResult:
    """Whole-route optimisation of a closed pipe for length: every node, the segment
    lengths, the lead-out and theta free. Fast least-squares passes trade length against
    the closure's residuals (ends, clearance with its margin, Eq. 19), then the
    constrained program of :mod:`fpro.refine.shorten` (SLSQP, the closure an equality)
    finishes; the strict verification decides each result and the shortest pipe that
    still closes is returned (``closed`` itself when none does). Where that pipe's die
    would chatter, the program is solved once more with the die-tilt rows
    (:class:`~fpro.refine.shorten.DieTilt`, docs/routing.md). ``machine`` is required:
    its die bound k·A0/R ≤ 1 joins Eq. (11); ``machine=None`` explicitly means no die bound
    (a path with no machine, e.g. geometry-only tests)."""
    if not closed.closed:
        return closed
    config = config or ClosureConfig()
    path = closed.path
    target = _vector(target_position, "target_position")
    direction = _vector(target_direction_out, "target_direction_out")
    target_tangent = -direction / np.linalg.norm(direction)
    node_limits = NodeLimits.from_limits(limits, machine)
    judge = _Judge(target, target_tangent, field, clearance_radius, limits, node_limits,
                   machine, config)
    best = closed
    design = _design_of(closed)
    if design.s.size < 3:
        return closed
    for weight in weights:
        evaluations = 0
        for w in (weight, 0.0):  # shorten, then polish the ends without the length term
            design, njev = _whole_route_lsq(design, path, target, target_tangent, field,
                                            clearance_radius, node_limits, config, w)
            evaluations += njev
        cand, check = judge.candidate(design, path)
        if check.closed and cand.length < best.path.length:
            best = _closed_result(cand, check, closed.iterations + evaluations,
                                  design.lead_out)  # fmt: skip
        else:
            design = _design_of(best)
    return _smooth_die(_shorten_slsqp(best, judge), judge)


def shorten_closed(
    closed: ClosureResult,
    task: PipeTask,
    field: DistanceField,
    limits: BendLimits,
    *,
    machine: MachineParams | None,
    config: ClosureConfig | None = None,
) -> ClosureResult:
    """:func:`shorten_route` for a scene task: its target port and collision radius.

    ``machine`` is required: the scene's ``scene.manufacturing.machine`` adds the die bound
    k·A0/R ≤ 1; ``machine=None`` explicitly means no die bound (a path with no machine,
    e.g. geometry-only tests)."""
    return shorten_route(closed, task.target.position, task.target.direction, field, limits,
                         clearance_radius=task.radius, config=config, machine=machine)


def _whole_route_lsq(design: Design, path: PipePath, target: FloatArray,
                     target_tangent: FloatArray, field: DistanceField, clearance_radius: float,
                     node_limits: NodeLimits, config: ClosureConfig, length_weight: float,
                     margin_mm: float | None = None) -> tuple[Design, int]:  # fmt: skip
    """One least-squares pass over every node of ``design`` (the closure's residuals, plus
    ``length_weight`` per mm of pipe); the design it ends at and its Jacobian count."""
    problem = TailProblem(design, design.s.size, True, path.start.position, path.start.frame,
                          target, target_tangent, field, clearance_radius, node_limits,
                          config, collision_margin_mm=margin_mm,
                          length_weight=length_weight)  # fmt: skip
    res = least_squares(problem.fun, problem.x0(), jac=problem.jac,
                        bounds=(problem.lower, problem.upper), method="trf", x_scale=1.0,
                        tr_solver="lsmr", max_nfev=config.max_evaluations)  # fmt: skip
    return problem.design_at(res.x).projected(node_limits), int(res.njev or 0)


def _design_of(closed: ClosureResult) -> Design:
    """The :class:`Design` of a closure result (its last segment is the lead-out)."""
    p = closed.path
    return Design(p.nodes_s[:-1].copy(), p.nodes_kappa[:-1].copy(), p.nodes_tau[:-1].copy(),
                  float(closed.lead_out_mm), p.theta)


#: SLSQP iterations of the constrained shortening, and the clearance margins (mm beyond
#: the pipe radius at the coarse samples) tried in turn while the fine check fails.
SLSQP_ITERATIONS = 150
SLSQP_MARGINS_MM = (1.0, 2.0)


def _chatters(path: PipePath, machine: MachineParams) -> bool:
    """Whether the die program of ``path`` would chatter (docs/manufacturing.md)."""
    from fpro.manufacturing.program import path_chatter

    return not path_chatter(path, machine).ok


def _smooth_die(closed: ClosureResult, judge: _Judge) -> ClosureResult:
    """``closed`` where its die does not chatter; else the program of
    :func:`_slsqp_closures` with the rows of :class:`~fpro.refine.shorten.DieTilt` added:
    the first result that closes and whose die does not chatter, even when it is longer
    (a shorter pipe the machine cannot bend as designed is no gain), else ``closed``."""
    machine = judge.machine
    if machine is None or not _chatters(closed.path, machine):
        return closed
    die = DieTilt.of_machine(machine, judge.node_limits, 2.0 * closed.path.length)
    for result in _slsqp_closures(closed, judge, die):
        if not _chatters(result.path, machine):
            return result
    return closed


def _slsqp_closures(closed: ClosureResult, judge: _Judge,
                    die: DieTilt | None = None) -> Iterator[ClosureResult]:  # fmt: skip
    """The constrained program of :mod:`fpro.refine.shorten` from a closed pipe, once per
    clearance margin: each result that the strict verification closes (after a polish
    without the length term where SLSQP stopped short of the exact ends)."""
    path, j = closed.path, judge
    for margin in SLSQP_MARGINS_MM:
        program = LengthProgram.around(_design_of(closed), path.start.position,
                                       path.start.frame, j.target, j.target_tangent, j.field,
                                       j.clearance_radius, j.node_limits, j.config, margin,
                                       die)  # fmt: skip
        x, iterations = program.solve(program.problem.x0(), SLSQP_ITERATIONS)
        design = program.problem.design_at(x).projected(j.node_limits)
        cand, check = j.candidate(design, path)
        if not check.closed:
            design, _ = _whole_route_lsq(design, path, j.target, j.target_tangent, j.field,
                                         j.clearance_radius, j.node_limits, j.config, 0.0,
                                         margin)  # fmt: skip
            cand, check = j.candidate(design, path)
        if check.closed:
            yield _closed_result(cand, check, closed.iterations + iterations, design.lead_out)


def _shorten_slsqp(closed: ClosureResult, judge: _Judge) -> ClosureResult:
    """The first closed result of :func:`_slsqp_closures` if it is shorter, else
    ``closed``."""
    for result in _slsqp_closures(closed, judge):
        return result if result.path.length < closed.path.length else closed
    return closed
