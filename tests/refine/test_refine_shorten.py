"""Whole-route shortening (SLSQP), the free-space reference length and bend reversal."""

from __future__ import annotations

import numpy as np

from fpro.geometry.hermite import crossing_tau
from fpro.manufacturing.feasible import NodeLimits
from fpro.manufacturing.params import BendLimits
from fpro.refine import close_route, shorten_route, shortest_free_space


def test_crossing_tau_is_the_torsion_where_kappa_changes_sign():
    # kappa 0.004 -> -0.002: zero at weight 2/3, where tau 0.003 -> 0.0 is 0.001
    np.testing.assert_allclose(crossing_tau(0.004, 0.003, -0.002, 0.0), 0.001)
    assert crossing_tau(0.004, 0.003, 0.002, 0.001) == 0.0  # same sign: nothing crosses
    assert crossing_tau(0.0, 0.0, -0.002, 0.001) == 0.0  # starts at zero: no sign change


def test_node_limits_allow_negative_kappa_only_with_bend_reversal():
    plain = NodeLimits.from_limits(BendLimits())
    mirrored = NodeLimits.from_limits(BendLimits(bend_reversal=True))
    node = (np.array([-0.005]), np.array([0.004]))
    assert not plain.node_ok(*node)[0] and mirrored.node_ok(*node)[0]
    assert plain.project(*node)[0][0] == 0.0
    assert mirrored.project(*node)[0][0] == -0.005


def test_shortening_keeps_the_closure_and_never_lengthens(kit):
    pipe = kit.known_pipe()
    end = pipe.sample(1.0)
    target, direction = end.xyz[-1], -end.tangent[-1]
    route = kit.route_from(pipe, np.array([0.002, -0.002]), np.array([0.001, 0.0]))
    closed = close_route(route, target, direction, kit.OpenSpace(), kit.LIMITS,
                         clearance_radius=kit.RADIUS, machine=None)
    assert closed.closed
    short = shorten_route(closed, target, direction, kit.OpenSpace(), kit.LIMITS,
                          clearance_radius=kit.RADIUS, machine=None)
    assert short.closed and short.path.length <= closed.path.length + 1e-9
    m = kit.measure(short.path, target, -direction, kit.OpenSpace(), kit.RADIUS)
    assert m.position_error_mm <= 0.5 and m.angle_error_deg <= 0.5
    assert m.mvr_percent == 0.0 and m.nodes_eq19 and m.zero_ends and m.lead_out_straight


def test_the_free_space_reference_of_a_straight_task_is_its_length():
    # target 400 mm straight ahead: the shortest manufacturable pipe is the straight line
    found = shortest_free_space(np.zeros(3), np.array([0.0, 0.0, 1.0]),
                                np.array([0.0, 0.0, 400.0]), np.array([0.0, 0.0, -1.0]),
                                25.0, BendLimits(), machine=None, starts=2)
    assert found.path is not None and found.lengths_mm
    assert abs(found.length_mm - 400.0) < 2.0
    # every start that closed is kept, shortest first, as closed and as shortened
    assert found.starts[0].shortened is found.path
    assert list(found.lengths_mm) == sorted(found.lengths_mm)
    for one in found.starts:
        assert one.closed.length >= one.shortened.length - 0.5
    end = found.path.sample(1.0)
    assert np.linalg.norm(end.xyz[-1] - [0.0, 0.0, 400.0]) <= 0.5


def test_an_s_bend_in_one_plane_needs_bend_reversal(kit):
    # offset 120 mm sideways, same direction: one plane, two opposite bends
    start, target = np.zeros(3), np.array([120.0, 0.0, 600.0])
    direction = np.array([0.0, 0.0, -1.0])
    plain = shortest_free_space(start, [0, 0, 1.0], target, direction, 25.0, BendLimits(),
                                machine=None, starts=3)
    mirrored = shortest_free_space(start, [0, 0, 1.0], target, direction, 25.0,
                                   BendLimits(bend_reversal=True), machine=None, starts=3)
    assert mirrored.path is not None and plain.path is not None
    assert mirrored.path.nodes_kappa.min() < 0.0  # the second bend is reversed
    # without reversal the plane must twist by torsion (|tau| <= 1/(2 R_min)): longer
    assert mirrored.length_mm < plain.length_mm - 5.0
    samples = mirrored.path.sample(0.5)
    kappa, tau = np.abs(samples.kappa), samples.tau
    assert np.all(kappa * kappa + tau * tau <= kappa / 100.0 * (1 + 1e-6) + 1e-18)


def test_a_route_that_ends_in_1_mm_steps_still_closes(kit):
    # a policy slowing down near the port: its last nodes 1 mm apart (< ds_min = 6 mm)
    pipe = kit.known_pipe()
    end = pipe.sample(1.0)
    target, direction = end.xyz[-1], -end.tangent[-1]
    s, kappa, tau = (np.array(a) for a in pipe.nodes)
    s, kappa, tau = s[:-2], kappa[:-2], tau[:-2]
    steps = s[-1] + np.arange(1, 6, dtype=float)
    route = type(pipe)(np.concatenate([s, steps]), np.concatenate([kappa, np.full(5, 0.002)]),
                       np.concatenate([tau, np.zeros(5)]), pipe.start, pipe.diameter)
    closed = close_route(route, target, direction, kit.OpenSpace(), kit.LIMITS,
                         clearance_radius=kit.RADIUS, machine=None)
    assert closed.closed
    assert np.diff(closed.path.nodes_s).min() >= 6.0 - 1e-9
