"""Feed scheduling: the program slows the pusher so that no axis exceeds its limits."""

from __future__ import annotations

import numpy as np
import pytest

from fpro.geometry.path import PipePath, StartPose
from fpro.manufacturing.params import AxisLimits, BendLimits, MachineParams
from fpro.manufacturing.program import build_program

START = StartPose(np.zeros(3), np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]))
#: a 3-D pipe with fast changes of curvature and torsion (policy-like 20 mm nodes)
PIPE = PipePath(
    np.array([0, 20, 40, 60, 80, 100, 120, 140, 160, 180, 200, 240.0]),
    np.array([0, 0.006, 0.002, 0.007, 0.001, 0.006, 0.003, 0.007, 0.002, 0.004, 0, 0]),
    np.array([0, 0.002, -0.001, 0.002, 0.0, -0.002, 0.001, -0.001, 0.001, 0.0, 0, 0]),
    START, 25.0, "zigzag")
LIMITS = BendLimits()


def _measured_ratio(program, limits: AxisLimits) -> float:
    """Axis speed and acceleration against the limits, measured from the program's own
    time stamps and positions (not from its stored kinematics)."""
    t, worst = program.t, 0.0
    for axis in ("x", "y", "a", "b"):
        q = program.positions[axis]
        v = np.gradient(q, t, edge_order=2)
        a = np.gradient(v, t, edge_order=2)
        v_max, a_max = limits.of(axis)
        worst = max(worst, np.abs(v).max() / v_max, np.sqrt(np.abs(a).max() / a_max))
    return float(worst)


@pytest.mark.parametrize("feed", [1.5, 5.0, 20.0, 50.0])
def test_no_axis_exceeds_its_limits_at_any_feed(feed):
    params = MachineParams(v_z_mm_s=feed)
    program = build_program(PIPE, params, LIMITS)
    # within every axis limit; the 20 mm zigzag swings the die (chatter, test_chatter.py)
    assert program.within_axis_limits and program.report.ok
    assert _measured_ratio(program, params.axes) <= 1.0 + 2e-3
    # the feed never exceeds v_z: the program takes at least the constant-feed time
    assert program.t[-1] >= program.trajectory.z[-1] / feed - 1e-9
    assert np.all(np.diff(program.t) > 0.0)


def test_a_feed_within_every_limit_is_not_slowed():
    params = MachineParams(v_z_mm_s=0.05)
    program = build_program(PIPE, params, LIMITS)
    np.testing.assert_allclose(program.t, program.trajectory.z / 0.05, rtol=1e-12)


def test_at_a_fast_feed_the_program_is_slowed_where_the_die_moves():
    fast = build_program(PIPE, MachineParams(v_z_mm_s=50.0), LIMITS)
    constant = fast.trajectory.z[-1] / 50.0
    assert fast.t[-1] > 1.5 * constant  # slowed down, not refused
    unlimited = AxisLimits(xy_speed_mm_s=1e9, xy_acceleration_mm_s2=1e9, ab_speed_deg_s=1e9,
                           ab_acceleration_deg_s2=1e9, feed_acceleration_mm_s2=1e9)
    free = build_program(PIPE, MachineParams(v_z_mm_s=50.0, axes=unlimited), LIMITS)
    np.testing.assert_allclose(free.t[-1], constant, rtol=1e-9)
