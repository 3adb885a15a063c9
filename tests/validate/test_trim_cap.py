"""The automatic transition trim is bounded by what free bending adds (2 k A0)."""

from __future__ import annotations

import pytest

from fpro.validate.pipeline import ValidationConfig, validate_scan
from fpro.validate.scan import ScanSimConfig, simulate_design

from .conftest import curved_design


@pytest.mark.slow
def test_a_long_straight_end_is_trimmed_no_more_than_the_cap():
    design = curved_design()
    # 300 mm of straight pipe before the design: more than free bending's transition
    scan = simulate_design(design, ScanSimConfig(n_points=40_000, seed=5, lead_in_mm=300.0))
    capped = validate_scan(design, scan.points)
    assert capped.trim["auto_cap_mm"] == pytest.approx(120.0)
    assert capped.trim["start_mm"] == pytest.approx(120.0)
    free = validate_scan(design, scan.points, ValidationConfig(max_auto_trim_mm=1e6))
    assert free.trim["start_mm"] > 250.0
    # a trim the user gives is taken as given
    given = validate_scan(design, scan.points, ValidationConfig(trim_start_mm=300.0))
    assert given.trim["start_mm"] == 300.0 and given.trim["mode_start"] == "given"


@pytest.mark.slow
def test_the_scan_of_another_pipe_fails_several_checks():
    import numpy as np

    from fpro.geometry.path import PipePath

    design = curved_design()
    other = PipePath(nodes_s=np.linspace(0.0, 1000.0, 7),
                     nodes_kappa=[0.0, 0.006, 0.004, 0.008, 0.002, 0.007, 0.0],
                     nodes_tau=[0.0, -0.002, 0.003, -0.001, 0.002, 0.001, 0.0],
                     start=design.start, diameter=design.diameter)  # fmt: skip
    config = ScanSimConfig(n_points=40_000, seed=3, noise_mm=0.2, kappa_factor=1.0)
    own = validate_scan(design, simulate_design(design, config).points)
    assert all(check.passed for check in own.checks)
    foreign = validate_scan(design, simulate_design(other, config).points)
    failed = [check.name for check in foreign.checks if not check.passed]
    assert len(failed) >= 3, failed
    assert foreign.trim["start_mm"] <= 120.0 and foreign.trim["end_mm"] <= 120.0
