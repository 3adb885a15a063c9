"""The scan simulator: every perturbation does what its option says."""

from __future__ import annotations

import numpy as np
import pytest

from fpro.validate.polyline import Polyline
from fpro.validate.scan import ScanSimConfig, _occlusion_mask, simulate_design

from .conftest import curved_design


def _design_frame(sim):
    inv = np.linalg.inv(sim.transform)
    return sim.points @ inv[:3, :3].T + inv[:3, 3], sim.axis_xyz @ inv[:3, :3].T + inv[:3, 3]


def test_clean_scan_lies_on_the_tube_around_the_springback_axis():
    design = curved_design()
    clean = {"noise_mm": 0.0, "occlusion_fraction": 0.0, "outlier_fraction": 0.0}
    cfg = ScanSimConfig(n_points=20_000, transform=False, kappa_factor=0.9, seed=1, **clean)
    sim = simulate_design(design, cfg)
    assert sim.points.shape == (20_000, 3)
    assert np.allclose(sim.transform, np.eye(4))
    near = Polyline(sim.axis_xyz).closest(sim.points)
    inner = (near.s > 1) & (near.s < sim.axis_s[-1] - 1)
    assert np.allclose(near.distance[inner], 12.5, atol=0.02)
    # Transitions: straight lead-in before the design's start, along its start tangent.
    assert sim.axis_s[-1] == pytest.approx(design.length + 80.0, abs=0.5)
    lead = sim.axis_xyz[sim.axis_s <= 40.0]
    t0 = design.start_frame[0]
    assert np.allclose(np.cross(lead - design.start.position, t0), 0.0, atol=1e-9)
    # Springback: less curvature than the design, so the end is elsewhere.
    assert np.linalg.norm(sim.axis_xyz[-1] - design.sample().xyz[-1]) > 20.0


def test_noise_outliers_and_rigid_transform():
    cfg = ScanSimConfig(n_points=30_000, noise_mm=0.3, outlier_fraction=0.02, seed=3)
    sim = simulate_design(curved_design(), cfg)
    rot = sim.transform[:3, :3]
    assert np.allclose(rot @ rot.T, np.eye(3)) and np.linalg.det(rot) == pytest.approx(1.0)
    assert np.abs(sim.transform[:3, 3]).max() > 1.0  # moved somewhere
    pts, axis = _design_frame(sim)
    d = Polyline(axis).closest(pts).distance - 12.5
    n_out = len(sim.points) - 30_000
    assert n_out == round(0.02 * 30_000 / 0.98)
    on = np.abs(d) < 2.0
    assert on.sum() >= 30_000 - 5 and on.sum() < 30_000 + 0.2 * n_out
    assert np.std(d[on]) == pytest.approx(0.3, rel=0.05)


def test_occluded_share_and_density_contrast():
    cfg = ScanSimConfig(
        n_points=60_000, noise_mm=0.0, outlier_fraction=0.0, transform=False,
        occlusion_fraction=0.3, density_contrast=3.0, seed=7,
    )  # fmt: skip
    mask = _occlusion_mask(1080.0, cfg, np.random.default_rng(0))
    assert 0.3 <= mask.mean() < 0.36
    sim = simulate_design(curved_design(), cfg)
    near = Polyline(sim.axis_xyz).closest(sim.points)
    # Angle of each point about the axis, from a zero direction ref = T x z (the design
    # never runs along z).
    i = np.clip(np.searchsorted(sim.axis_s, near.s), 0, len(sim.axis_s) - 1)
    tangent = np.gradient(sim.axis_xyz, axis=0)[i]
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    ref = np.cross(tangent, [0.0, 0.0, 1.0])
    ref /= np.linalg.norm(ref, axis=1, keepdims=True)
    radial = sim.points - near.point
    ang = np.arctan2(np.sum(np.cross(ref, radial) * tangent, 1), np.sum(ref * radial, 1))
    counts, _, _ = np.histogram2d(near.s, ang, bins=[108, 12])
    empty = np.mean(counts < 0.15 * np.median(counts[counts > 0]))
    assert 0.2 < empty < 0.4  # about 30 % hidden (cells straddle patch edges)
    seen = counts[counts > 0.5 * np.median(counts)]
    assert np.percentile(seen, 95) / np.percentile(seen, 5) > 1.5  # uneven density


def test_same_seed_same_scan_and_other_seed_other_scan():
    cfg = ScanSimConfig(n_points=2_000, seed=5)
    a = simulate_design(curved_design(), cfg)
    b = simulate_design(curved_design(), cfg)
    c = simulate_design(curved_design(), cfg.model_copy(update={"seed": 6}))
    assert np.array_equal(a.points, b.points)
    assert not np.allclose(a.transform, c.transform)
