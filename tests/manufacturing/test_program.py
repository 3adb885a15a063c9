"""Program assembly: kinematics on non-uniform times, peaks, springback, export files."""

import csv
import json

import numpy as np
import pytest

from fpro.manufacturing.freebend import DieLimitError
from fpro.manufacturing.params import BendLimits, MachineParams
from fpro.manufacturing.program import CSV_COLUMNS, axis_kinematics, build_program

PARAMS = MachineParams()
LIMITS = BendLimits()


def _helix(n=301, length=300.0, kappa=0.008, tau=0.002, seed=None):
    if seed is None:
        s = np.linspace(0.0, length, n)
    else:  # non-uniform samples: steps drawn in [0.5, 1.5] x the mean step
        steps = np.random.default_rng(seed).uniform(0.5, 1.5, n - 1)
        s = np.concatenate(([0.0], np.cumsum(steps))) * (length / steps.sum())
    return s, np.full_like(s, kappa), np.full_like(s, tau)


def test_velocities_match_the_closed_form_on_non_uniform_times():
    kappa, tau = 0.008, 0.002
    s, k, t = _helix(n=2001, kappa=kappa, tau=tau, seed=1)
    prog = build_program((s, k, t), PARAMS, LIMITS)
    tr = prog.trajectory
    vz = PARAMS.v_z_mm_s
    omega = tau * vz  # dΣα_z/dt, rad/s
    expected = {
        "z": np.full_like(s, vz),
        "x": tr.U_y * omega * np.cos(tr.phi_z),
        "y": -tr.U_y * omega * np.sin(tr.phi_z),
        "a": tr.alpha_A * omega * np.sin(tr.phi_z),
        "b": tr.alpha_A * omega * np.cos(tr.phi_z),
    }
    for axis, v in expected.items():
        scale = np.max(np.abs(v))
        np.testing.assert_allclose(prog.velocity[axis], v, atol=1e-4 * scale, err_msg=axis)
    accel_x = -tr.U_y * omega**2 * np.sin(tr.phi_z)
    inner = slice(2, -2)
    np.testing.assert_allclose(
        prog.acceleration["x"][inner], accel_x[inner], atol=1e-2 * np.max(np.abs(accel_x))
    )
    peaks = prog.peaks()
    assert peaks["velocity"]["z_mm_s"] == pytest.approx(vz)
    for axis in ("a", "b"):
        peak = np.degrees(np.max(np.abs(expected[axis])))
        assert peaks["velocity"][f"{axis}_deg_s"] == pytest.approx(peak, rel=1e-4)


def test_axis_kinematics_is_exact_for_quadratics_on_uneven_steps():
    t = np.array([0.0, 0.1, 0.5, 0.6, 1.5, 2.0])
    v, a = axis_kinematics(t, 3.0 * t**2 - t)
    np.testing.assert_allclose(v[1:-1], 6.0 * t[1:-1] - 1.0, rtol=1e-12)
    assert np.all(np.isfinite(a))


def test_springback_feeds_a_scaled_curvature_and_is_recorded():
    s, k, t = _helix(kappa=0.006, tau=0.0)
    plain = build_program((s, k, t), PARAMS, LIMITS)
    sprung = build_program((s, k, t), PARAMS, LIMITS, springback=1.1)
    np.testing.assert_allclose(sprung.trajectory.kappa, 1.1 * k)
    assert np.all(sprung.trajectory.alpha_A > plain.trajectory.alpha_A)
    assert sprung.to_json()["springback"] == 1.1
    # k A0 κ = 60 · 0.006 · 3 = 1.08 > 1: the die cannot follow the over-bend.
    with pytest.raises(DieLimitError):
        build_program((s, k, t), PARAMS, LIMITS, springback=3.0)


def test_die_violation_refuses_unless_allowed_and_then_is_reported():
    s, k, t = _helix(kappa=0.008, tau=0.0)
    k[100:111] = 0.02
    with pytest.raises(DieLimitError, match=r"s = 100\.000 mm"):
        build_program((s, k, t), PARAMS, LIMITS)
    prog = build_program((s, k, t), PARAMS, LIMITS, allow_violations=True)
    doc = prog.to_json()
    assert doc["mvr_percent"] == pytest.approx(100 * 11 / 301)
    rules = {v["rule"]: v for v in doc["violations"]}
    assert rules["die_size"]["first_index"] == 100
    assert rules["die_size"]["s_end_mm"] == 110.0
    assert rules["min_radius"]["count"] == 11
    assert doc["allow_violations"] is True


def test_write_produces_the_three_files(tmp_path):
    s, k, t = _helix()
    prog = build_program(
        (s, k, t), MachineParams(k=1.2, A0_mm=35.0), BendLimits(R_min_mm=90.0), name="helix"
    )
    paths = prog.write(tmp_path / "out")
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        "program.csv",
        "program.json",
        "program.png",
    ]
    with paths["csv"].open() as handle:
        rows = list(csv.reader(handle))
    assert tuple(rows[0]) == CSV_COLUMNS
    table = np.array(rows[1:], dtype=float)
    assert table.shape == (s.size, len(CSV_COLUMNS))
    np.testing.assert_allclose(table[:, 0], prog.t, rtol=1e-11)
    np.testing.assert_allclose(table[:, 4], np.degrees(prog.trajectory.phi_A), rtol=1e-11)
    doc = json.loads(paths["json"].read_text())
    assert (doc["k"], doc["A0_mm"], doc["v_z_mm_s"], doc["R_min_mm"]) == (1.2, 35.0, 1.5, 90.0)
    assert doc["radius_form"] == "helix" and doc["springback"] == 1.0
    assert doc["path_name"] == "helix" and doc["sample_count"] == s.size
    assert doc["path_length_mm"] == 300.0
    assert set(doc["peaks"]["velocity"]) == {"z_mm_s", "x_mm_s", "y_mm_s", "a_deg_s", "b_deg_s"}
    assert doc["peaks"]["acceleration"]["b_deg_s2"] >= 0.0
    assert doc["mvr_percent"] == 0.0 and doc["violations"] == []
    assert paths["png"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
