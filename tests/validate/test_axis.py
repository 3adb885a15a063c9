"""Detection-sphere axis extraction: accuracy on hard simulated scans, gaps, non-tubes."""

from __future__ import annotations

import numpy as np
import pytest

from fpro.validate.axis import NotATubeError, extract_axis
from fpro.validate.polyline import Polyline, arc_length
from fpro.validate.scan import ScanSimConfig, simulate_cloud, simulate_design

from .conftest import HARD, curved_design


def _compare(extracted: np.ndarray, truth: np.ndarray) -> tuple[float, float, float]:
    """RMS distance to the true axis, worst end gap and relative length error."""
    if np.linalg.norm(extracted[0] - truth[0]) > np.linalg.norm(extracted[0] - truth[-1]):
        extracted = extracted[::-1]
    d = Polyline(truth).closest(extracted).distance
    end_gap = np.linalg.norm(extracted[[0, -1]] - truth[[0, -1]], axis=1).max()
    rel_len = abs(arc_length(extracted)[-1] / arc_length(truth)[-1] - 1.0)
    return float(np.sqrt(np.mean(d**2))), float(end_gap), rel_len


def test_accuracy_on_the_hard_scan(hard_scan):
    """Issue 6: 1 m pipe, 0.2 mm noise, 30 % occluded, 1 % outliers, random rigid transform:
    axis within 1 mm RMS of the true perturbed axis, radius within 0.3 mm."""
    axis = extract_axis(hard_scan.points, 12.5)
    rms, end_gap, rel_len = _compare(axis.xyz, hard_scan.axis_xyz)
    assert rms < 1.0
    assert abs(axis.radius - hard_scan.radius) < 0.3
    assert end_gap < 2.0  # followed to both ends of the tube
    assert rel_len < 0.01
    # Mapping back to the design frame gives the same agreement (rigid motion).
    inv = np.linalg.inv(hard_scan.transform)
    back = axis.xyz @ inv[:3, :3].T + inv[:3, 3]
    true_back = hard_scan.axis_xyz @ inv[:3, :3].T + inv[:3, 3]
    assert _compare(back, true_back)[0] == pytest.approx(rms, rel=1e-6)


def test_accuracy_on_another_seed_and_a_sparser_cloud():
    sim = simulate_design(curved_design(), ScanSimConfig(n_points=40_000, seed=5, **HARD))
    axis = extract_axis(sim.points, 12.5)
    rms, end_gap, _ = _compare(axis.xyz, sim.axis_xyz)
    assert rms < 1.0 and end_gap < 2.0
    assert abs(axis.radius - 12.5) < 0.3
    assert axis.inlier_fraction > 0.9


def _helix(kappa: float, tau: float, length: float, spacing: float = 0.5):
    w = np.hypot(kappa, tau)
    a, b = kappa / w**2, tau / w**2
    th = w * np.linspace(0, length, int(length / spacing) + 1)
    xyz = np.stack([a * np.cos(th), a * np.sin(th), b * th], 1)
    t = np.stack([-a * w * np.sin(th), a * w * np.cos(th), np.full_like(th, b * w)], 1)
    n = np.stack([-np.cos(th), -np.sin(th), 0 * th], 1)
    return xyz, np.stack([t, n, np.cross(t, n)], 1)


def test_tight_helix_of_another_radius():
    """R = 8 mm tube on a helix of bending radius 60 mm (kappa r = 0.13)."""
    xyz, frames = _helix(1 / 60, 0.004, 500)
    cfg = ScanSimConfig(n_points=30_000, noise_mm=0.1, occlusion_fraction=0.15, seed=2)
    sim = simulate_cloud(xyz, frames, 8.0, cfg)
    axis = extract_axis(sim.points, 8.0)
    rms, end_gap, _ = _compare(axis.xyz, sim.axis_xyz)
    assert rms < 0.5 and end_gap < 4.0
    assert abs(axis.radius - 8.0) < 0.15


def test_bridges_a_gap_around_the_whole_tube():
    xyz, frames = _helix(1 / 150, 0.002, 600)
    sim = simulate_cloud(
        xyz,
        frames,
        12.5,
        ScanSimConfig(n_points=40_000, occlusion_fraction=0, outlier_fraction=0, seed=4),
    )
    s = Polyline(sim.axis_xyz).closest(sim.points).s
    gap = (s > 300) & (s < 350)  # a 50 mm stretch with no point at all
    axis = extract_axis(sim.points[~gap], 12.5)
    rms, end_gap, rel_len = _compare(axis.xyz, sim.axis_xyz)
    assert end_gap < 4.0 and rel_len < 0.01  # marched across the gap to the far end
    assert rms < 0.5


@pytest.mark.parametrize("kind", ["plane", "blob"])
def test_not_a_tube(kind):
    rng = np.random.default_rng(0)
    if kind == "plane":
        pts = np.column_stack([rng.uniform(0, 500, 20_000), rng.uniform(0, 300, 20_000),
                               rng.normal(0, 0.2, 20_000)])  # fmt: skip
    else:
        pts = rng.normal(0, 100, (20_000, 3))
    with pytest.raises(NotATubeError):
        extract_axis(pts, 12.5)
