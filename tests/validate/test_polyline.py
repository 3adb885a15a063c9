"""Exact point-to-polyline distances and arc-length resampling."""

from __future__ import annotations

import numpy as np
import pytest

from fpro.validate.polyline import Polyline, arc_length, resample


def test_closest_matches_brute_force_on_dense_segments():
    rng = np.random.default_rng(0)
    t = np.linspace(0, 3 * np.pi, 400)
    xyz = np.stack([80 * np.cos(t), 80 * np.sin(t), 20 * t], axis=1)
    line = Polyline(xyz)
    pts = xyz[rng.integers(0, len(xyz), 200)] + rng.normal(0, 10, (200, 3))
    near = line.closest(pts)
    # Brute force: every segment, exact projection.
    a, d = xyz[:-1], np.diff(xyz, axis=0)
    tt = np.clip(np.einsum("pkj,kj->pk", pts[:, None] - a, d) / np.sum(d * d, 1), 0, 1)
    foot = a + tt[..., None] * d
    dist = np.linalg.norm(pts[:, None] - foot, axis=2)
    assert np.allclose(near.distance, dist.min(axis=1), atol=1e-9)
    assert np.allclose(np.linalg.norm(near.point - pts, axis=1), near.distance)
    s_ref = arc_length(xyz)
    best = np.argmin(dist, axis=1)
    s_brute = s_ref[best] + tt[np.arange(200), best] * np.linalg.norm(d[best], axis=1)
    assert np.allclose(near.s, s_brute, atol=1e-9)


def test_closest_beyond_the_ends_clamps_to_them():
    line = Polyline(np.array([[0.0, 0, 0], [10, 0, 0], [20, 0, 0]]))
    near = line.closest(np.array([[-5.0, 3, 0], [26, 0, 8], [12, 4, 0]]))
    assert np.allclose(near.distance, [np.hypot(5, 3), 10.0, 4.0])
    assert np.allclose(near.s, [0.0, 20.0, 12.0])


@pytest.mark.parametrize("spacing", [0.7, 5.0, 13.0])
def test_resample_keeps_ends_and_spacing(spacing):
    t = np.linspace(0, np.pi, 1000)
    xyz = np.stack([100 * np.cos(t), 100 * np.sin(t), 0 * t], axis=1)
    s, pts = resample(xyz, spacing)
    step = np.diff(s)
    assert np.allclose(step, step[0]) and step[0] <= spacing + 1e-12
    assert step[0] > spacing * (1 - 1 / len(step)) - 1e-9  # as few points as possible
    assert np.allclose(pts[[0, -1]], xyz[[0, -1]])
    assert s[-1] == pytest.approx(arc_length(xyz)[-1])
