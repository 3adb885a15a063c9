"""Sampled κ(s), τ(s) profiles for the machine tests (plain numpy, no geometry needed)."""

from collections.abc import Callable

import numpy as np
import pytest
from scipy.interpolate import CubicHermiteSpline

#: Hermite nodes (s, κ, τ) with zero node slopes (Eq. 17-18), inside Eq. (19) for R_min 100.
NODES_S = np.array([0.0, 40.0, 90.0, 150.0, 200.0])
NODES_KAPPA = np.array([0.0, 0.006, 0.009, 0.004, 0.0])
NODES_TAU = np.array([0.0, 0.002, -0.001, 0.001, 0.0])


def _hermite_profile(spacing: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A C¹ profile (zero-slope cubic Hermite) sampled every ``spacing`` mm."""
    s = np.linspace(0.0, NODES_S[-1], round(NODES_S[-1] / spacing) + 1)
    zero = np.zeros_like(NODES_S)
    kappa = CubicHermiteSpline(NODES_S, NODES_KAPPA, zero)(s)
    tau = CubicHermiteSpline(NODES_S, NODES_TAU, zero)(s)
    return s, kappa, tau


def _step_profile(spacing: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A helix whose curvature jumps from 0.004 to 0.008 at s = 100 mm (a κ discontinuity)."""
    s = np.linspace(0.0, 200.0, round(200.0 / spacing) + 1)
    kappa = np.where(s < 100.0, 0.004, 0.008)
    tau = np.full_like(s, 0.002)
    return s, kappa, tau


Profile = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]


@pytest.fixture
def hermite_profile() -> Profile:
    return _hermite_profile


@pytest.fixture
def step_profile() -> Profile:
    return _step_profile
