"""Die mapping (Eq. 7-10) against the stage formulas Eq. (1)-(6) and its invariants."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from fpro.errors import InputError
from fpro.manufacturing.freebend import DieLimitError, die_trajectory, helix_microelement
from fpro.manufacturing.params import MachineParams

PARAMS = MachineParams()  # paper: k = 1.5, v_z = 1.5 mm/s; A0 = 40 mm


def test_die_mapping_on_a_helix_matches_eq_1_to_6():
    kappa, tau, l0 = 0.008, 0.002, 200.0
    s = np.linspace(0.0, l0, 401)
    tr = die_trajectory(s, np.full_like(s, kappa), np.full_like(s, tau), PARAMS)

    # Eq. (7) and the stage formulas, by hand.
    R0 = kappa / (kappa**2 + tau**2)
    P0 = 2 * np.pi * tau / (kappa**2 + tau**2)
    k, A0, vz = PARAMS.k, PARAMS.A0_mm, PARAMS.v_z_mm_s
    alpha_A = np.arcsin(k * A0 / R0)  # Eq. (1)
    U_y = R0 - R0 * np.cos(alpha_A)
    alpha_z = 2 * np.pi * l0 * P0 / ((2 * np.pi * R0) ** 2 + P0**2)  # Eq. (4)
    t1 = R0 * alpha_A / vz  # Eq. (3)
    t2 = l0 / vz  # Eq. (6)

    np.testing.assert_allclose(tr.R0, R0, rtol=1e-14)
    np.testing.assert_allclose(tr.P0, P0, rtol=1e-14)
    np.testing.assert_allclose(tr.alpha_A, alpha_A, rtol=1e-14)
    np.testing.assert_allclose(tr.U_y, U_y, rtol=1e-12)
    # Eq. (2): pose at the end of stage 1 (first sample).
    first = (tr.P_x[0], tr.P_y[0], tr.phi_A[0], tr.phi_B[0])
    np.testing.assert_allclose(first, (0.0, U_y, -alpha_A, 0.0), rtol=1e-12, atol=1e-15)
    # Eq. (4)-(5): total rotation and pose at the end of stage 2 (last sample).
    assert tr.phi_z[-1] == pytest.approx(alpha_z, rel=1e-12)
    last = (tr.P_x[-1], tr.P_y[-1], tr.phi_A[-1], tr.phi_B[-1])
    expected = (
        U_y * np.sin(alpha_z),
        U_y * np.cos(alpha_z),
        -alpha_A * np.cos(alpha_z),
        alpha_A * np.sin(alpha_z),
    )
    np.testing.assert_allclose(last, expected, rtol=1e-12)
    # Eq. (3), (6), (10): stage durations.
    assert tr.t[0] == pytest.approx(t1, rel=1e-12)
    assert tr.t[-1] - tr.t[0] == pytest.approx(t2, rel=1e-12)
    np.testing.assert_allclose(tr.z, vz * tr.t, rtol=1e-14)


@given(
    kappa=st.floats(0.0, 0.02),
    tau=st.floats(-0.01, 0.01),
    d=st.floats(0.01, 20.0),
)
def test_alpha_z_is_torsion_times_distance(kappa, tau, d):
    """Eq. (8) literally, 2π d P0 / ((2π R0)² + P0²), equals τ·d (docs/equations.md, Eq. 8)."""
    s = np.array([0.0, d])
    kappa_arr, tau_arr = np.full(2, kappa), np.full(2, tau)
    tr = die_trajectory(s, kappa_arr, tau_arr, PARAMS, on_die_violation="clip")
    if kappa > 1e-9:
        R0, P0 = kappa / (kappa**2 + tau**2), 2 * np.pi * tau / (kappa**2 + tau**2)  # Eq. (7)
        literal = 2 * np.pi * d * P0 / ((2 * np.pi * R0) ** 2 + P0**2)
        assert tr.alpha_z[1] == pytest.approx(literal, rel=1e-9, abs=1e-15)
    assert tr.alpha_z[1] == tau * d
    assert tr.alpha_z[0] == 0.0  # d^1 = 0


def _max_axis_steps(s, kappa, tau, params=PARAMS):
    tr = die_trajectory(s, kappa, tau, params)
    axes = np.stack([tr.P_x, tr.P_y, tr.phi_A, tr.phi_B])
    return np.max(np.abs(np.diff(axes, axis=1)), axis=1)


def test_c1_profile_gives_a_trajectory_without_jumps(hermite_profile, step_profile):
    spacings = (2.0, 1.0, 0.5, 0.25)
    smooth = np.array([_max_axis_steps(*hermite_profile(h)) for h in spacings])
    # Max step per axis shrinks in proportion to the spacing: bounded velocity.
    assert np.all(smooth[0] > 0.0)
    np.testing.assert_allclose(smooth[1:] / smooth[:-1], 0.5, rtol=0.1)
    jumpy = np.array([_max_axis_steps(*step_profile(h)) for h in spacings])
    # Every axis jumps at s = 100 mm by an amount that does not shrink with the spacing.
    for axis in range(4):
        assert jumpy[-1, axis] > 0.9 * jumpy[0, axis] > 0.0


def test_bending_radius_form_equals_helix_for_planar_arcs_and_differs_for_helices():
    s = np.linspace(0.0, 100.0, 101)
    kappa = np.linspace(0.001, 0.01, 101)
    helix, bending = (MachineParams(radius_form=f) for f in ("helix", "bending"))
    planar = [die_trajectory(s, kappa, np.zeros_like(s), p) for p in (helix, bending)]
    for name in ("alpha_A", "U_y", "P_x", "P_y", "phi_A", "phi_B", "t"):
        np.testing.assert_allclose(getattr(planar[0], name), getattr(planar[1], name), rtol=1e-14)
    tau = np.full_like(s, 0.003)
    spatial = [die_trajectory(s, kappa, tau, p) for p in (helix, bending)]
    # 1/R0 = (κ²+τ²)/κ > κ: the helix form tilts the die further.
    assert np.all(spatial[0].alpha_A > spatial[1].alpha_A)
    np.testing.assert_allclose(spatial[1].alpha_A, np.arcsin(1.5 * 40.0 * kappa), rtol=1e-14)
    np.testing.assert_array_equal(spatial[0].phi_z, spatial[1].phi_z)


def test_straight_points_are_no_bend_and_the_start_time_is_continuous():
    s = np.linspace(0.0, 10.0, 11)
    tr = die_trajectory(s, np.zeros_like(s), np.zeros_like(s), PARAMS)
    assert np.all(np.isinf(tr.R0))
    for name in ("alpha_A", "U_y", "P_x", "P_y", "phi_A", "phi_B", "alpha_z"):
        assert np.all(getattr(tr, name) == 0.0), name
    kA0 = PARAMS.k * PARAMS.A0_mm
    assert tr.t[0] == pytest.approx(kA0 / PARAMS.v_z_mm_s)  # limit R0 α_A -> k A0
    nearly = die_trajectory(s, np.full_like(s, 1e-9), np.zeros_like(s), PARAMS)
    assert nearly.t[0] == pytest.approx(tr.t[0], rel=1e-9)


def test_die_bound_violation_is_a_clear_error_or_clipped_on_request():
    s = np.linspace(0.0, 100.0, 101)
    kappa = np.where((s >= 40.0) & (s <= 50.0), 0.02, 0.005)  # k A0 κ = 1.2 in [40, 50]
    with pytest.raises(DieLimitError) as info:
        die_trajectory(s, kappa, np.zeros_like(s), PARAMS)
    msg = str(info.value)
    assert "\n" not in msg
    assert "k*A0/R at s = 40.000 mm = 1.2" in msg
    assert "11 of 101 samples" in msg
    tr = die_trajectory(s, kappa, np.zeros_like(s), PARAMS, on_die_violation="clip")
    bad = ~tr.die_ok
    assert bad.sum() == 11
    np.testing.assert_allclose(tr.alpha_A[bad], np.pi / 2)
    assert np.all(np.isfinite(tr.U_y))


def test_zero_curvature_with_torsion_breaks_the_die_bound():
    s = np.linspace(0.0, 10.0, 11)
    kappa = np.zeros_like(s)
    tau = np.where(s == 5.0, 0.001, 0.0)
    with pytest.raises(DieLimitError, match=r"s = 5\.000 mm = inf"):
        die_trajectory(s, kappa, tau, PARAMS)
    R0, _ = helix_microelement(kappa, tau)
    assert R0[5] == 0.0


@pytest.mark.parametrize(
    ("s", "kappa", "tau", "field"),
    [
        ([0.0, 1.0, 1.0], [0.0] * 3, [0.0] * 3, "s[2]"),
        ([0.0, 1.0, 2.0], [0.0, np.inf, 0.0], [0.0] * 3, "kappa[1]"),
        ([0.0, 1.0, 2.0], [0.0] * 3, [0.0, np.nan, 0.0], "tau[1]"),
        ([0.0], [0.0], [0.0], "s"),
        ([0.0, 1.0], [0.0] * 3, [0.0] * 2, "kappa"),
    ],
)
def test_bad_profiles_name_the_field(s, kappa, tau, field):
    with pytest.raises(InputError) as info:
        die_trajectory(s, kappa, tau, PARAMS)
    assert info.value.field == field


def test_a_reversed_bend_tilts_the_die_the_other_way_through_its_centre():
    # an S-bend: kappa from +1/200 through 0 to -1/200 per mm, no torsion (bend reversal)
    s = np.linspace(0.0, 100.0, 101)
    kappa = 0.005 * np.cos(np.pi * s / 100.0)
    traj = die_trajectory(s, kappa, np.zeros_like(s), PARAMS)
    mirror = die_trajectory(s, np.abs(kappa), np.zeros_like(s), PARAMS)
    np.testing.assert_allclose(np.abs(traj.alpha_A), mirror.alpha_A)
    bent = np.abs(kappa) > 1e-9
    assert np.all(np.sign(traj.U_y[bent]) == np.sign(kappa[bent]))  # the die crosses its centre
    assert np.max(np.abs(np.diff(traj.P_y))) < 2.0 * np.max(np.abs(np.diff(mirror.P_y))) + 1e-9
