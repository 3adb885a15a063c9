"""Chatter check of the die program: reversal bursts and one-sample snaps."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml
from scipy.interpolate import CubicHermiteSpline

from fpro.manufacturing.chatter import chatter, turning_points
from fpro.manufacturing.params import AxisLimits, BendLimits, ChatterLimits, MachineParams
from fpro.manufacturing.program import build_program

from .test_cli_machine import PATH_DOC, invoke
from .test_feed import PIPE as ZIGZAG  # curvature 0.006 / 0.002 alternating every 20 mm

PARAMS = MachineParams()
LIMITS = BendLimits()


def test_turning_points_count_swings_above_the_threshold_only():
    z = np.linspace(0.0, 100.0, 2001)
    q = 3.0 * np.sin(2 * np.pi * z / 20.0)  # 5 periods: extrema at z = 5, 15, ..., 95
    rev, swing = turning_points(q, 1.0)
    assert rev.size == 10  # neither end is a turning point
    np.testing.assert_allclose(z[rev], 5.0 + 10.0 * np.arange(10), atol=0.05)
    assert turning_points(q[z <= 97.0], 2.5)[0].size == 9  # z = 95 not come back from by 2.5
    assert swing[0] == pytest.approx(3.0, abs=1e-3) and np.all(swing[1:] > 5.99)
    wiggle = q + 0.4 * np.sin(2 * np.pi * z / 0.5)  # wiggles of 0.8 mm peak to peak
    assert turning_points(wiggle, 1.0)[0].size == 10
    assert turning_points(q, 6.5)[0].size == 0  # no swing reaches 6.5


def _hermite(nodes_s, nodes_k, nodes_t, spacing=1.0):
    s = np.arange(0.0, nodes_s[-1] + spacing / 2, spacing)
    zero = np.zeros(len(nodes_s))
    return (s, CubicHermiteSpline(nodes_s, nodes_k, zero)(s),
            CubicHermiteSpline(nodes_s, nodes_t, zero)(s))  # fmt: skip


def test_one_smooth_bend_does_not_chatter():
    profile = _hermite([0.0, 60.0, 140.0, 200.0], [0.0, 0.008, 0.008, 0.0], [0.0] * 4)
    program = build_program(profile, PARAMS, LIMITS)
    assert program.chatter.ok and program.manufacturable
    assert program.chatter.reversals["a"] == 1  # the bend's own up and down
    assert program.to_json()["chatter"]["ok"] is True


def test_a_die_swinging_every_20_mm_is_a_reversal_burst():
    program = build_program(ZIGZAG, PARAMS, LIMITS)
    assert program.within_axis_limits and program.report.ok  # feed and Eq. 11 are fine
    bursts = [e for e in program.chatter.events if e.kind == "reversals"]
    assert {e.axis for e in bursts} == {"y", "a"}  # no torsion to speak of: X, B stay put
    a = next(e for e in bursts if e.axis == "a")
    assert a.count == 9 and 15.0 < a.amplitude < 30.0  # deg
    assert a.s_start_mm == pytest.approx(20.0, abs=1.0)
    assert a.s_end_mm == pytest.approx(180.0, abs=1.0)
    assert not program.manufacturable
    # the same swings spread over more than the window are no burst
    loose = MachineParams(axes=AxisLimits(chatter=ChatterLimits(window_mm=30.0)))
    assert build_program(ZIGZAG, loose, LIMITS).chatter.ok


def test_a_bend_that_stops_in_one_sample_is_a_snap():
    s = np.arange(0.0, 201.0)
    kappa = np.where(s <= 100.0, 0.008, 0.0)  # the die must drop from 28.7 deg to 0
    program = build_program((s, kappa, np.zeros_like(s)), PARAMS, LIMITS)
    snaps = [e for e in program.chatter.events if e.kind == "snap"]
    assert {e.axis for e in snaps} == {"y", "a"}
    snap_a = next(e for e in snaps if e.axis == "a")
    assert snap_a.amplitude == pytest.approx(math.degrees(math.asin(60.0 * 0.008)), rel=1e-9)
    assert (snap_a.s_start_mm, snap_a.s_end_mm) == (100.0, 101.0)
    assert not program.manufacturable


def test_a_near_straight_twisted_stretch_leaves_the_die_centred():
    """κ = 101 τ² with τ ~ 1e-8 (the routes' straight stretches on the Eq. 19 boundary) has
    R0 = 101 mm: taken literally the helix form of Eq. (8) would tilt the die to
    arcsin(k A0 / R0) = 36.4° on a straight tube; below DIE_STRAIGHT_KAPPA it stays put."""
    s = np.arange(0.0, 201.0)
    tau = np.where(s > 100.0, 2e-8, 0.0)
    kappa = np.where(s > 100.0, 101.0 * tau**2, 0.0)
    program = build_program((s, kappa, tau), PARAMS, LIMITS)
    assert np.abs(program.positions["a"]).max() < 1e-6
    assert program.chatter.ok and program.manufacturable


def test_a_steep_but_spread_ramp_is_no_snap():
    s = np.arange(0.0, 201.0)
    profile = _hermite([0.0, 95.0, 105.0, 200.0], [0.0, 0.0, 0.01, 0.01], [0.0] * 4)
    report = chatter(*[np.asarray(x) for x in (s, s, s)],
                     build_program(profile, PARAMS, LIMITS).positions)  # fmt: skip
    assert not [e for e in report.events if e.kind == "snap"]


def test_machine_summary_names_chatter_and_program_json_lists_it(tmp_path):
    nodes = [{"s": float(s), "kappa": float(k), "tau": float(t)} for s, k, t in
             zip(ZIGZAG.nodes_s, ZIGZAG.nodes_kappa, ZIGZAG.nodes_tau, strict=True)]  # fmt: skip
    path_file = tmp_path / "zigzag.json"
    path_file.write_text(json.dumps({**PATH_DOC, "nodes": nodes}))
    result = invoke(path_file, "--out", tmp_path / "prog")
    assert result.exit_code == 0, result.output
    assert "NOT manufacturable as designed" in result.output
    assert "chatter: 2 reversal burst(s), 0 snap(s)" in result.output
    assert "axis A reverses 9 times" in result.output
    doc = json.loads((tmp_path / "prog" / "program.json").read_text())
    assert doc["manufacturable"] is False and doc["chatter"]["ok"] is False
    assert doc["chatter"]["window_mm"] == 60.0  # k A0 of the default machine
    assert [e["axis"] for e in doc["chatter"]["events"]] == ["Y", "A"]


def test_chatter_thresholds_come_from_the_scene(tmp_path):
    from fpro.scene import load_scene

    spec = load_scene("simple").spec.model_dump(mode="json")
    spec["manufacturing"] = {"axes": {"chatter": {"max_reversals": 20}}}
    scene_file = tmp_path / "lenient.yaml"
    scene_file.write_text(yaml.safe_dump(spec))
    nodes = [{"s": float(s), "kappa": float(k), "tau": float(t)} for s, k, t in
             zip(ZIGZAG.nodes_s, ZIGZAG.nodes_kappa, ZIGZAG.nodes_tau, strict=True)]  # fmt: skip
    path_file = tmp_path / "zigzag.json"
    path_file.write_text(json.dumps({**PATH_DOC, "nodes": nodes}))
    result = invoke(path_file, "--out", tmp_path / "prog", "--scene", scene_file)
    assert result.exit_code == 0, result.output
    assert "chatter: none; manufacturable" in result.output
    doc = json.loads((tmp_path / "prog" / "program.json").read_text())
    assert doc["chatter"]["limits"]["max_reversals"] == 20
