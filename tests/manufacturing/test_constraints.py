"""Manufacturability rules: Eq. (11), die bound, Eq. (19)-(20), MVR, continuity, report."""

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from fpro.errors import InputError
from fpro.manufacturing.constraints import ContinuityLimits, die_ok, manufacturability, mvr_percent
from fpro.manufacturing.feasible import eq11_ok, eq19_kappa_bounds, eq19_ok, eq20_ok
from fpro.manufacturing.params import BendLimits, MachineParams

PARAMS = MachineParams()
LIMITS = BendLimits()  # R_min = 100 mm


def test_eq11_and_die_bound_hand_cases():
    #                ok     R0=50  R0=0 (κ=0<|τ|)  straight  R0=R_min exactly
    kappa = np.array([0.005, 0.02, 0.0, 0.0, 0.01])
    tau = np.array([0.001, 0.0, 0.001, 0.0, 0.0])
    np.testing.assert_array_equal(eq11_ok(kappa, tau, 100.0), [True, False, False, True, True])
    # k A0 = 60 mm: the die needs R ≥ 60 mm.
    np.testing.assert_array_equal(die_ok(kappa, tau, PARAMS), [True, False, False, True, True])
    bending = MachineParams(radius_form="bending")
    np.testing.assert_array_equal(die_ok(kappa, tau, bending), [True, False, True, True, True])


def test_mvr_hand_cases_and_batch_shape():
    kappa = np.array([[0.005, 0.02, 0.0, 0.0], [0.005, 0.005, 0.005, 0.02]])
    tau = np.array([[0.0, 0.0, 0.001, 0.0], [0.0, 0.0, 0.0, 0.0]])
    np.testing.assert_allclose(mvr_percent(kappa, tau, LIMITS, PARAMS), [50.0, 25.0])
    # The die bound counts on its own: R_min 10 mm passes Eq. 11 at R = 20 mm, the die fails.
    loose = BendLimits(R_min_mm=10.0)
    assert mvr_percent(np.array([0.05, 0.001]), np.zeros(2), loose, PARAMS) == 50.0
    assert mvr_percent(np.zeros(7), np.zeros(7), LIMITS, PARAMS) == 0.0  # straight pipe


R_MIN = st.floats(10.0, 500.0)
KAPPA = st.floats(-0.01, 0.12)
TAU = st.floats(-0.06, 0.06)


@given(kappa=KAPPA, tau=TAU, r_min=R_MIN)
def test_eq19_is_inside_eq20(kappa, tau, r_min):
    if eq19_ok(kappa, tau, r_min):
        assert eq20_ok(kappa, tau, BendLimits(R_min_mm=r_min, bend_reversal=True))
        # without bend reversal a negative curvature is outside the node range
        assert eq20_ok(kappa, tau, BendLimits(R_min_mm=r_min)) == (kappa >= 0.0)


@given(kappa=KAPPA, tau=TAU, r_min=R_MIN)
def test_eq19_is_eq11_away_from_the_boundary(kappa, tau, r_min):
    # Eq. (11) rearranged: g <= 0; a reversed bend (kappa < 0) counts by its size
    g = kappa * kappa - abs(kappa) / r_min + tau * tau
    assume(abs(g) > 1e-12 / r_min**2)
    assert bool(eq19_ok(kappa, tau, r_min)) == bool(eq11_ok(kappa, tau, r_min)) == (g <= 0)


def test_eq20_is_strictly_larger_than_eq19():
    corner = (0.01, 0.005)  # in Eq. (20) for R_min = 100 mm, R0 = 80 mm
    assert eq20_ok(*corner, LIMITS) and not eq19_ok(*corner, 100.0)
    lo, hi = eq19_kappa_bounds(np.array([0.0, 0.005, 0.006]), 100.0)
    np.testing.assert_allclose(lo[:2], [0.0, 0.005])
    np.testing.assert_allclose(hi[:2], [0.01, 0.005])
    assert np.isnan(lo[2]) and np.isnan(hi[2])


def test_continuity_check_flags_a_jump_but_not_a_c1_profile(hermite_profile, step_profile):
    for h in (1.0, 0.1):
        smooth = manufacturability(*hermite_profile(h), LIMITS, PARAMS)
        assert not smooth.masks["kappa_continuity"].any()
        assert not smooth.masks["tau_continuity"].any()
        report = manufacturability(*step_profile(h), LIMITS, PARAMS)
        (jump,) = [v for v in report.violations() if v.rule == "kappa_continuity"]
        assert jump.count == 1
        assert jump.s_start_mm < 100.0 <= jump.s_end_mm
        assert jump.s_end_mm - jump.s_start_mm == pytest.approx(h)
        assert jump.worst == pytest.approx(0.004)
    # A tighter tolerance (steep ramps allowed only over 500 mm) flags the Hermite profile.
    strict = manufacturability(
        *hermite_profile(1.0), LIMITS, PARAMS, continuity=ContinuityLimits(min_ramp_mm=500.0)
    )
    assert strict.masks["kappa_continuity"].any()


def test_report_names_the_violating_ranges():
    s = np.linspace(0.0, 100.0, 101)
    kappa = np.full_like(s, 0.005)
    kappa[20:31] = 0.012  # R0 = 83 mm < R_min on s = 20..30 mm
    tau = np.zeros_like(s)
    tau[70] = 0.004  # R0 = 0.005/(0.005² + 0.004²) = 122 mm: still fine
    tau[80:83] = 0.005  # R0 = 100 mm: on the boundary, fine
    tau[90:92] = 0.0051  # R0 = 98 mm < R_min
    report = manufacturability(s, kappa, tau, LIMITS, PARAMS)
    eq11 = [v for v in report.violations() if v.rule == "min_radius"]
    assert [(v.first, v.last, v.s_start_mm, v.s_end_mm) for v in eq11] == [
        (20, 30, 20.0, 30.0),
        (90, 91, 90.0, 91.0),
    ]
    assert eq11[0].worst == pytest.approx(1 / 0.012)
    assert report.mvr_percent == pytest.approx(100 * 13 / 101)
    assert not report.masks["die_size"].any()
    assert not report.ok
    assert "min_radius: samples 20..30 (s = 20.000..30.000 mm)" in str(eq11[0])


def test_springback_scales_the_curvature_seen_by_the_die():
    s = np.linspace(0.0, 10.0, 11)
    kappa = np.full_like(s, 0.015)  # k A0 κ = 0.9 (bending radius 66.7 mm)
    limits = BendLimits(R_min_mm=50.0)
    assert manufacturability(s, kappa, 0 * s, limits, PARAMS).mvr_percent == 0.0
    over = manufacturability(s, kappa, 0 * s, limits, PARAMS, springback=1.2)
    assert over.masks["die_size"].all()
    assert not over.masks["min_radius"].any()  # Eq. 11 judges the designed pipe
    with pytest.raises(InputError, match="springback"):
        manufacturability(s, kappa, 0 * s, limits, PARAMS, springback=0.0)


def test_eq19_lower_bound_is_accurate_at_tiny_torsion():
    from fpro.manufacturing.feasible import eq19_kappa_bounds, eq19_ok

    R = 100.0
    tau = 1e-7
    lo, _ = eq19_kappa_bounds(tau, R)
    # exact lower root of k^2 - k/R + tau^2 = 0 is R tau^2 (1 + R^2 tau^2 + ...)
    assert lo == pytest.approx(R * tau**2, rel=1e-9)
    assert bool(eq19_ok(2.0 * R * tau**2, tau, R))
    assert not bool(eq19_ok(0.5 * R * tau**2, tau, R))
