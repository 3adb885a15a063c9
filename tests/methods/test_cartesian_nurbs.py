"""NURBS evaluation of the Cartesian routers: exact circles, finite differences, batching."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from fpro.errors import InputError
from fpro.methods.cartesian.nurbs import (
    NurbsCurve,
    basis_matrices,
    clamped_uniform_knots,
    curvature_torsion,
    evaluate_batch,
)

R = 75.0


def quarter_circle() -> NurbsCurve:
    """The rational quadratic quarter circle of radius R in the plane z = 10."""
    pts = np.array([[R, 0.0, 10.0], [R, R, 10.0], [0.0, R, 10.0]])
    return NurbsCurve.clamped(pts, np.array([1.0, math.sqrt(0.5), 1.0]), 2)


def elevated_quarter_circle() -> NurbsCurve:
    """The same arc as a rational cubic (degree elevation in homogeneous coordinates)."""
    q = quarter_circle()
    hw = np.concatenate([q.control_points * q.weights[:, None], q.weights[:, None]], axis=1)
    elevated = np.stack([hw[0], (hw[0] + 2 * hw[1]) / 3, (2 * hw[1] + hw[2]) / 3, hw[2]])
    return NurbsCurve.clamped(elevated[:, :3] / elevated[:, 3:], elevated[:, 3], 3)


@pytest.mark.parametrize("make", [quarter_circle, elevated_quarter_circle])
def test_rational_circle_has_curvature_one_over_r_and_no_torsion(make):
    curve = make()
    u = np.linspace(*curve.domain, 41)
    xyz = curve.points(u)
    np.testing.assert_allclose(np.linalg.norm(xyz[:, :2], axis=1), R, rtol=1e-13)
    kappa, tau = curve.curvature_torsion(u)
    np.testing.assert_allclose(kappa, 1.0 / R, rtol=1e-12)
    np.testing.assert_allclose(tau, 0.0, atol=1e-15)
    assert curve.length == pytest.approx(0.5 * math.pi * R, rel=1e-12)


def test_arc_length_samples_are_one_mm_apart_along_the_arc():
    curve = elevated_quarter_circle()
    smp = curve.sample(1.0)
    assert smp.s[0] == 0.0 and smp.s[-1] == pytest.approx(0.5 * math.pi * R, rel=1e-12)
    np.testing.assert_allclose(np.diff(smp.s[:-1]), 1.0)
    # the polar angle of each sample is its arc length over R (true arc-length spacing)
    angle = np.arctan2(smp.xyz[:, 1], smp.xyz[:, 0])
    np.testing.assert_allclose(angle, smp.s / R, atol=1e-10)
    np.testing.assert_allclose(smp.xyz[[0, -1]], curve.control_points[[0, -1]], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(smp.tangent, axis=1), 1.0, rtol=1e-14)


def _spatial_curve(degree: int) -> NurbsCurve:
    rng = np.random.default_rng(7 + degree)
    n = 9
    pts = np.cumsum(rng.uniform(-60.0, 60.0, (n, 3)) + np.array([80.0, 0.0, 0.0]), axis=0)
    return NurbsCurve.clamped(pts, rng.uniform(0.5, 2.0, n), degree)


@pytest.mark.parametrize("degree", [3, 4])
def test_analytic_kappa_tau_match_finite_differences_of_points(degree):
    """Derivatives by central differences of C(u) alone (no basis derivatives), 5-point
    stencils; kappa and tau from them agree with the analytic ones."""
    curve = _spatial_curve(degree)
    knots = np.unique(curve.knots)
    # inside knot spans (the curve is only C^(p-1) across knots)
    u = np.concatenate([np.linspace(a + 0.2, b - 0.2, 4)
                        for a, b in itertools.pairwise(knots)])  # fmt: skip
    h = 1e-3

    def c(x):
        return curve.points(x)

    d1 = (c(u - 2 * h) - 8 * c(u - h) + 8 * c(u + h) - c(u + 2 * h)) / (12 * h)
    d2 = (-c(u - 2 * h) + 16 * c(u - h) - 30 * c(u) + 16 * c(u + h) - c(u + 2 * h)) / (12 * h * h)
    h3 = 1e-2  # 7-point stencil, O(h^4)
    d3 = (c(u - 3 * h3) - 8 * c(u - 2 * h3) + 13 * c(u - h3) - 13 * c(u + h3)
          + 8 * c(u + 2 * h3) - c(u + 3 * h3)) / (8 * h3**3)  # fmt: skip
    kappa_fd, tau_fd = curvature_torsion(d1, d2, d3)
    kappa, tau = curve.curvature_torsion(u)
    np.testing.assert_allclose(kappa, kappa_fd, rtol=1e-6)
    np.testing.assert_allclose(tau, tau_fd, rtol=1e-5, atol=1e-9)
    assert np.abs(tau).max() > 1e-4  # a genuinely spatial curve


def test_curvature_from_arc_length_samples_matches_the_turning_of_the_tangent():
    """kappa = |dT/ds|: the angle between consecutive unit tangents 1 mm apart."""
    curve = _spatial_curve(3)
    smp = curve.sample(1.0)
    t = smp.tangent[:-1]
    turn = np.arccos(np.clip(np.sum(t[1:] * t[:-1], axis=1), -1.0, 1.0))
    mid = 0.5 * (smp.kappa[:-2] + smp.kappa[1:-1])
    interior = np.ones(len(turn), bool)
    interior[[0, -1]] = False
    np.testing.assert_allclose(turn[interior], mid[interior], rtol=2e-2, atol=2e-5)


def test_batch_evaluation_equals_single_curves():
    curves = [_spatial_curve(4), _spatial_curve(4)]
    curves[1] = NurbsCurve.clamped(curves[1].control_points[::-1], curves[1].weights, 4)
    u = np.linspace(*curves[0].domain, 57)
    basis = basis_matrices(curves[0].knots, 4, u, order=3)
    batch = evaluate_batch(basis, np.stack([c.control_points for c in curves]),
                           np.stack([c.weights for c in curves]))  # fmt: skip
    for b, curve in enumerate(curves):
        np.testing.assert_allclose(batch[:, b], curve.derivatives(u, 3), rtol=1e-10, atol=1e-9)


def test_clamped_curve_interpolates_its_end_points_along_the_end_legs():
    curve = _spatial_curve(4)
    d = curve.derivatives(np.array(curve.domain), order=1)
    np.testing.assert_allclose(d[0], curve.control_points[[0, -1]], atol=1e-10)
    legs = curve.control_points[[1, -1]] - curve.control_points[[0, -2]]
    cos = np.sum(d[1] * legs, axis=1) / np.linalg.norm(d[1], axis=1) / np.linalg.norm(legs, axis=1)
    np.testing.assert_allclose(cos, 1.0, rtol=1e-12)


def test_straight_curve_has_zero_curvature_and_torsion():
    pts = np.linspace([0.0, 0.0, 0.0], [300.0, 40.0, -20.0], 7)
    curve = NurbsCurve.clamped(pts, np.ones(7), 3)
    kappa, tau = curve.curvature_torsion(np.linspace(*curve.domain, 30))
    assert np.all(kappa < 1e-12) and np.all(tau == 0.0)


def test_bad_curves_are_input_errors():
    with pytest.raises(InputError):
        clamped_uniform_knots(3, 3)
    with pytest.raises(InputError):
        NurbsCurve.clamped(np.zeros((5, 3)), -np.ones(5), 3)
    with pytest.raises(InputError):
        NurbsCurve.clamped(np.zeros((5, 2)), None, 3)
