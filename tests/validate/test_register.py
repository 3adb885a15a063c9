"""Axis registration: exact recovery of a rigid motion, transitions, reversed order."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from fpro.validate.axis import extract_axis
from fpro.validate.polyline import Polyline
from fpro.validate.register import register_axis
from fpro.validate.scan import ScanSimConfig, simulate_design

from .conftest import curved_design


def _rotation_error_deg(matrix: np.ndarray) -> float:
    return float(np.degrees(Rotation.from_matrix(matrix[:3, :3]).magnitude()))


@pytest.mark.parametrize("reverse", [False, True])
def test_recovers_a_rigid_motion_of_the_design_axis(reverse):
    design = Polyline(curved_design().sample(0.5).xyz)
    rng = np.random.default_rng(1)
    rot = Rotation.random(random_state=rng).as_matrix()
    shift = rng.uniform(-800, 800, 3)
    # The measured axis: the design with 30 mm straight extensions, moved and maybe reversed.
    xyz = design.xyz
    t0 = xyz[1] - xyz[0]
    t1 = xyz[-1] - xyz[-2]
    ext0 = xyz[0] - np.outer(np.linspace(30, 0.5, 60), t0 / np.linalg.norm(t0))
    ext1 = xyz[-1] + np.outer(np.linspace(0.5, 30, 60), t1 / np.linalg.norm(t1))
    axis = np.concatenate([ext0, xyz, ext1]) @ rot.T + shift
    axis = axis[::-1] if reverse else axis
    reg = register_axis(axis, design, 25.0)
    truth = np.eye(4)
    truth[:3, :3], truth[:3, 3] = rot, shift
    error = reg.matrix @ truth
    assert _rotation_error_deg(error) < 1e-3
    assert np.abs(error[:3, 3]).max() < 1e-2
    assert reg.ok and reg.median_mm < 1e-3


def test_registers_an_extracted_axis_without_springback(design):
    cfg = ScanSimConfig(n_points=40_000, kappa_factor=1.0, tau_factor=1.0, seed=21)
    sim = simulate_design(design, cfg)
    axis = extract_axis(sim.points, 12.5)
    reg = register_axis(axis.xyz, Polyline(design.sample(0.5).xyz), 25.0)
    error = reg.matrix @ sim.transform  # scan -> design after design -> scan: identity
    assert _rotation_error_deg(error) < 0.1
    centre = design.sample().xyz.mean(axis=0)
    assert np.linalg.norm(error[:3, :3] @ centre + error[:3, 3] - centre) < 0.5
    assert reg.inlier_fraction > 0.9


def test_flags_an_axis_of_another_shape():
    design = Polyline(curved_design().sample(0.5).xyz)
    other = np.column_stack([np.linspace(0, 1000, 400), np.zeros(400), np.zeros(400)])
    reg = register_axis(other, design, 25.0)
    assert not reg.ok and reg.inlier_fraction < 0.5
