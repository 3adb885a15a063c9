"""Closure that cannot succeed: the best result comes back marked ``closed = False``."""

from __future__ import annotations

import numpy as np
import pytest

from fpro.geometry.path import PipePath
from fpro.refine import close_route


def _straight_route(kit, length: float = 400.0) -> PipePath:
    s = np.arange(0.0, length + 1.0, 20.0)
    kappa = np.zeros_like(s)
    kappa[5:8] = 0.002
    return PipePath(s, kappa, np.zeros_like(s), kit.START, 25.0)


def _assert_honest_failure(kit, result, route, target, tangent, field) -> None:
    m = kit.measure(result.path, target, tangent, field, kit.RADIUS)
    assert not result.closed
    assert result.message.startswith("not closed: ")
    # the reported errors are the measured ones
    assert result.end_position_error_mm == pytest.approx(m.position_error_mm, abs=1e-4)
    assert result.end_angle_error_deg == pytest.approx(m.angle_error_deg, abs=1e-4)
    assert result.min_clearance_mm == pytest.approx(m.min_clearance_mm, abs=0.5)
    # and at least one requirement is really broken
    broken = (m.position_error_mm > 0.5 or m.angle_error_deg > 0.5
              or m.min_clearance_mm < 0.0 or m.mvr_percent > 0.0)
    assert broken
    assert np.array_equal(result.path.start.position, route.start.position)
    assert np.array_equal(result.path.start.tangent, route.start.tangent)


def test_target_behind_a_wall(kit) -> None:
    """A slab spans all of space between the ports: every pipe crosses it."""
    wall = kit.Wall(200.0, 250.0)
    route = _straight_route(kit)
    target, tangent = np.array([0.0, 0.0, 400.0]), np.array([0.0, 0.0, 1.0])
    result = close_route(route, target, -tangent, wall, kit.LIMITS, clearance_radius=kit.RADIUS,
                         machine=None)
    _assert_honest_failure(kit, result, route, target, tangent, wall)
    assert result.min_clearance_mm < 0.0
    assert "collides" in result.message


def test_turn_too_tight_for_r_min(kit) -> None:
    """Ending along +x inside a corridor of radius 40 around z: a curve with kappa <= 1/R
    that ends along +x spans >= R sin(pi/2) = 100 mm in x over its last quarter turn,
    while the tube's centre line may only use |x| <= 25 mm. No closure exists."""
    corridor = kit.Corridor(40.0)
    route = _straight_route(kit)
    target, tangent = np.array([0.0, 0.0, 300.0]), np.array([1.0, 0.0, 0.0])
    result = close_route(route, target, -tangent, corridor, kit.LIMITS,
                         clearance_radius=kit.RADIUS, machine=None)
    _assert_honest_failure(kit, result, route, target, tangent, corridor)
