"""Closure on constructed cases where an exact pipe is known to exist (issue 5)."""

from __future__ import annotations

import numpy as np
import pytest

from fpro.geometry.path import PipePath
from fpro.manufacturing.constraints import mvr_percent
from fpro.manufacturing.params import MachineParams
from fpro.refine import ClosureConfig, close_route
from fpro.refine.closure import _initial_design


def _target(pipe: PipePath) -> tuple[np.ndarray, np.ndarray]:
    smp = pipe.sample(0.5)
    return smp.xyz[-1].copy(), smp.tangent[-1].copy()


def _naive_errors(kit, route: PipePath, target: np.ndarray, tangent: np.ndarray):
    """Errors of the route completed the paper's way (κ ramp + straight lead-out aimed at
    the port): what the closure has to repair."""
    design = _initial_design(route, target, ClosureConfig())
    naive = PipePath(*design.nodes(), route.start, route.diameter)
    return kit.measure(naive, target, tangent, kit.OpenSpace(), kit.RADIUS)


def _assert_closed_pipe(kit, result, route, target, tangent, field, tol=(0.5, 0.5)):
    m = kit.measure(result.path, target, tangent, field, kit.RADIUS)
    assert result.closed, result.message
    assert m.position_error_mm <= tol[0]
    assert m.angle_error_deg <= tol[1]
    assert m.zero_ends and m.lead_out_straight
    assert m.nodes_in_ranges and m.nodes_eq19
    assert m.mvr_percent == 0.0
    assert m.min_clearance_mm >= 0.0
    # the start pose is never changed: same arrays, first sample at the port along T0
    assert np.array_equal(result.path.start.position, route.start.position)
    assert np.array_equal(result.path.start.tangent, route.start.tangent)
    assert np.array_equal(result.path.start.normal, route.start.normal)
    first = result.path.sample(1.0)
    assert np.allclose(first.xyz[0], route.start.position, atol=1e-12)
    assert np.allclose(first.tangent[0], route.start.tangent, atol=1e-12)
    # what the result reports is what it is (measured at 1 mm vs 0.5 mm here)
    assert result.end_position_error_mm == pytest.approx(m.position_error_mm, abs=1e-4)
    assert result.end_angle_error_deg == pytest.approx(m.angle_error_deg, abs=1e-4)
    assert result.lead_out_mm == pytest.approx(
        result.path.nodes.s[-1] - result.path.nodes.s[-2], rel=1e-12)
    return m


def test_perturbed_tail_closes_exactly(kit) -> None:
    pipe = kit.known_pipe()
    target, tangent = _target(pipe)
    route = kit.route_from(pipe, np.array([0.003, -0.003, 0.004]),
                           np.array([0.002, -0.002, 0.0015]), np.array([3.0, -2.0, 4.0]))
    naive = _naive_errors(kit, route, target, tangent)
    assert naive.position_error_mm > 3.0 and naive.angle_error_deg > 3.0  # a real miss
    result = close_route(route, target, -tangent, kit.OpenSpace(), kit.LIMITS,
                         clearance_radius=kit.RADIUS, machine=None)
    _assert_closed_pipe(kit, result, route, target, tangent, kit.OpenSpace())
    # far better than the tolerance: the solver drives the end residuals to ~0
    assert result.end_position_error_mm < 0.05 and result.end_angle_error_deg < 0.05
    assert result.iterations > 0


@pytest.mark.parametrize("seed", range(6))
def test_random_perturbations_close(kit, seed: int) -> None:
    rng = np.random.default_rng(seed)
    pipe = kit.known_pipe()
    target, tangent = _target(pipe)
    route = kit.route_from(pipe, rng.uniform(-0.003, 0.003, 4), rng.uniform(-0.002, 0.002, 4),
                           rng.uniform(-4.0, 4.0, 4))
    naive = _naive_errors(kit, route, target, tangent)
    assert naive.position_error_mm > 0.5 or naive.angle_error_deg > 0.5
    result = close_route(route, target, -tangent, kit.OpenSpace(), kit.LIMITS,
                         clearance_radius=kit.RADIUS, machine=None)
    _assert_closed_pipe(kit, result, route, target, tangent, kit.OpenSpace())


def test_route_ending_with_its_own_lead_out(kit) -> None:
    """Trailing straight segments become the lead-out; a zero last node ends the curve."""
    pipe = kit.known_pipe()
    target, tangent = _target(pipe)
    s, kappa, tau = (np.array(a) for a in pipe.nodes)
    kappa[-4:-2] += [0.001, -0.0015]
    s[-1] += 7.0  # the straight part overshoots by 7 mm
    route = PipePath(s, kappa, tau, pipe.start, pipe.diameter)
    result = close_route(route, target, -tangent, kit.OpenSpace(), kit.LIMITS,
                         clearance_radius=kit.RADIUS, machine=None)
    _assert_closed_pipe(kit, result, route, target, tangent, kit.OpenSpace())
    assert result.path.nodes.s.size == s.size  # no node appended


def test_closure_clears_an_obstacle_next_to_the_tail(kit) -> None:
    """A ball the naive completion cuts through; the exact pipe passes it at > 2 mm."""
    pipe = kit.known_pipe()
    target, tangent = _target(pipe)
    route = kit.route_from(pipe, np.array([0.003, 0.003, 0.004]), np.array([0.0, 0.0, 0.0]))
    design = _initial_design(route, target, ClosureConfig())
    naive = PipePath(*design.nodes(), route.start, route.diameter).sample(1.0)
    exact = pipe.sample(1.0)
    # put the ball beside the naive tail, on the far side from the exact pipe
    i = int(0.9 * len(naive.s))
    away = naive.xyz[i] - exact.xyz[np.argmin(np.linalg.norm(exact.xyz - naive.xyz[i], axis=1))]
    away /= np.linalg.norm(away)
    exact_gap = np.min(np.linalg.norm(exact.xyz - naive.xyz[i], axis=1))
    ball_r = 20.0
    centre = naive.xyz[i] + away * (ball_r + kit.RADIUS - 3.0)
    ball = kit.Ball(centre, ball_r)
    assert kit.measure(PipePath(*design.nodes(), route.start, route.diameter), target, tangent,
                       ball, kit.RADIUS).min_clearance_mm < 0.0  # naive tail collides
    assert kit.measure(pipe, target, tangent, ball, kit.RADIUS).min_clearance_mm > 2.0, \
        exact_gap
    result = close_route(route, target, -tangent, ball, kit.LIMITS, clearance_radius=kit.RADIUS,
                         machine=None)
    _assert_closed_pipe(kit, result, route, target, tangent, ball)


def test_tighter_tolerances_are_met(kit) -> None:
    pipe = kit.known_pipe()
    target, tangent = _target(pipe)
    route = kit.route_from(pipe, np.array([0.001, -0.001]), np.array([0.0005, 0.0005]))
    cfg = ClosureConfig(position_tol_mm=0.01, angle_tol_deg=0.01)
    result = close_route(route, target, -tangent, kit.OpenSpace(), kit.LIMITS,
                         clearance_radius=kit.RADIUS, config=cfg, machine=None)
    _assert_closed_pipe(kit, result, route, target, tangent, kit.OpenSpace(), tol=(0.01, 0.01))


def test_infeasible_route_nodes_are_repaired(kit) -> None:
    """A policy node inside the Eq. 20 box but outside Eq. 19 (kappa = 0, tau != 0)."""
    pipe = kit.known_pipe()
    target, tangent = _target(pipe)
    route = kit.route_from(pipe, np.array([-0.01, 0.0]), np.array([0.004, 0.0]))
    assert route.nodes.kappa[-2] == 0.0 and route.nodes.tau[-2] != 0.0
    result = close_route(route, target, -tangent, kit.OpenSpace(), kit.LIMITS,
                         clearance_radius=kit.RADIUS, machine=None)
    _assert_closed_pipe(kit, result, route, target, tangent, kit.OpenSpace())


def test_deterministic(kit) -> None:
    pipe = kit.known_pipe()
    target, tangent = _target(pipe)
    route = kit.route_from(pipe, np.array([0.002, -0.001]), np.array([0.001, 0.0]))
    a, b = (close_route(route, target, -tangent, kit.OpenSpace(), kit.LIMITS,
                        clearance_radius=kit.RADIUS, machine=None) for _ in range(2))
    for x, y in zip(a.path.nodes, b.path.nodes, strict=True):
        assert np.array_equal(x, y)


def test_die_bound_of_a_machine_is_respected(kit) -> None:
    """k·A0 = 120 mm > R_min: with the helix radius form every sample needs R0 >= 120 mm."""
    machine = MachineParams(k=1.5, A0_mm=80.0)
    pipe = kit.known_pipe()  # its nodes have R0 >= 140 mm
    target, tangent = _target(pipe)
    route = kit.route_from(pipe, np.array([0.002, 0.007]), np.array([0.0, 0.0]))
    assert route.nodes.kappa[-1] > 1 / 120  # the route breaks the die bound at its end
    result = close_route(route, target, -tangent, kit.OpenSpace(), kit.LIMITS,
                         clearance_radius=kit.RADIUS, machine=machine)
    _assert_closed_pipe(kit, result, route, target, tangent, kit.OpenSpace())
    smp = result.path.sample(0.5)
    assert float(mvr_percent(smp.kappa, smp.tau, kit.LIMITS, machine)) == 0.0
    bent = smp.kappa > 0
    r0 = smp.kappa[bent] / (smp.kappa[bent] ** 2 + smp.tau[bent] ** 2)
    assert r0.min() >= 120.0 * (1 - 1e-9)
