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
