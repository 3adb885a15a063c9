"""Springback calibration on simulated scans with known factors (issue 6: within 5 %)."""

from __future__ import annotations

import numpy as np
import pytest

from fpro.validate.axis import extract_axis
from fpro.validate.scan import ScanSimConfig, simulate_design
from fpro.validate.springback import estimate_springback, springback_path

from .conftest import HARD, curved_design, planar_design, straight_design


def test_scaled_path_scales_curvature_and_torsion():
    path = curved_design()
    made = springback_path(path, 0.9, 1.1).sample(1.0)
    ref = path.sample(1.0)
    assert np.allclose(made.kappa, 0.9 * ref.kappa) and np.allclose(made.tau, 1.1 * ref.tau)
    assert made.s[-1] == ref.s[-1]


@pytest.mark.parametrize(("kappa_factor", "tau_factor", "seed"), [(0.85, 0.9, 1), (1.08, 1.05, 2)])
def test_estimate_from_a_hard_scan_is_within_5_percent(kappa_factor, tau_factor, seed):
    cfg = ScanSimConfig(
        n_points=50_000, kappa_factor=kappa_factor, tau_factor=tau_factor, seed=seed, **HARD
    )
    path = curved_design()
    axis = extract_axis(simulate_design(path, cfg).points, 12.5)
    est = estimate_springback(path, axis.xyz, K_previous=1.2)
    assert est.kappa_scale == pytest.approx(kappa_factor, rel=0.02)
    assert est.tau_scale == pytest.approx(tau_factor, rel=0.05)
    assert est.K == pytest.approx(1.2 / kappa_factor, rel=0.05)
    assert est.rms_fit_mm < 0.5 < est.rms_design_mm
    # The arc-length match found the 40 mm lead-in of the scan (in its own direction).
    assert est.shift_mm == pytest.approx(40.0, abs=3.0)


def test_planar_design_holds_torsion_and_straight_pipe_gives_nothing():
    path = planar_design()
    axis = extract_axis(simulate_design(path, ScanSimConfig(n_points=30_000, seed=3)).points, 12.5)
    est = estimate_springback(path, axis.xyz)
    assert est.tau_scale is None
    assert est.kappa_scale == pytest.approx(0.95, rel=0.02)
    straight = straight_design(600.0)
    axis = extract_axis(
        simulate_design(straight, ScanSimConfig(n_points=20_000, seed=4)).points, 12.5
    )
    est = estimate_springback(straight, axis.xyz)
    assert est.K is None and est.kappa_scale is None
