"""Shared designs and simulated scans for the validation tests (kept small and cached)."""

from __future__ import annotations

import numpy as np
import pytest

from fpro.geometry.path import PipePath, StartPose
from fpro.validate.scan import ScanSimConfig, SimulatedScan, simulate_design

DIAMETER = 25.0


def curved_design(length: float = 1000.0) -> PipePath:
    """A 1 m free-form pipe inside the paper's ranges (kappa <= 0.01, |tau| <= 0.005)."""
    return PipePath(
        nodes_s=np.linspace(0.0, length, 7),
        nodes_kappa=[0.0, 0.008, 0.001, 0.007, 0.0, 0.009, 0.0],
        nodes_tau=[0.0, 0.003, -0.002, 0.0, 0.004, -0.003, 0.0],
        start=StartPose(np.zeros(3), np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])),
        diameter=DIAMETER,
        name="curved",
    )


def planar_design() -> PipePath:
    """Two opposite bends in one plane (no torsion)."""
    return PipePath(
        nodes_s=np.array([0.0, 200.0, 400.0, 600.0, 800.0]),
        nodes_kappa=[0.0, 0.008, 0.0, 0.008, 0.0],
        nodes_tau=[0.0, 0.0, 0.0, 0.0, 0.0],
        start=StartPose(np.zeros(3), np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])),
        diameter=DIAMETER,
    )


def straight_design(length: float = 1000.0) -> PipePath:
    return PipePath(
        nodes_s=[0.0, length], nodes_kappa=[0.0, 0.0], nodes_tau=[0.0, 0.0],
        start=StartPose(np.zeros(3), np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])),
        diameter=DIAMETER,
    )  # fmt: skip


#: The accuracy scenario of the issue: 0.2 mm noise, 30 % occluded in patches, 1 % outliers,
#: a random rigid transform.
HARD = {"noise_mm": 0.2, "occlusion_fraction": 0.3, "outlier_fraction": 0.01, "transform": True}


@pytest.fixture(scope="session")
def design() -> PipePath:
    return curved_design()


@pytest.fixture(scope="session")
def hard_scan(design: PipePath) -> SimulatedScan:
    cfg = ScanSimConfig(n_points=80_000, kappa_factor=0.92, tau_factor=0.95, seed=11, **HARD)
    return simulate_design(design, cfg)
