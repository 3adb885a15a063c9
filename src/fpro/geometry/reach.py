"""The τ reach of the Eq. (19) disk for a radius given by its inverse, as plain arithmetic.

``κ² + τ² ≤ |κ|/R`` (Eq. 11 without division, docs/equations.md) allows
``|τ| ≤ sqrt(|κ|/R − κ²)`` at κ. The expression runs on numpy arrays and, compiled, on
scalars inside numba kernels: :mod:`fpro.manufacturing.feasible` wraps it for the
environment's action map, and the centre-line fitter (below manufacturing) uses it directly.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike


def tau_reach(kappa: ArrayLike, inv_radius: float, torsion_ratio: float = math.inf) -> ArrayLike:
    """Largest |τ| at κ: sqrt(max(|κ|·inv_radius − κ², 0)) (0 outside the disk's κ range),
    and with a finite ``torsion_ratio`` at most that multiple of |κ| (a torsion cone)."""
    reach = np.sqrt(np.maximum(np.abs(kappa) * inv_radius - kappa * kappa, 0.0))
    if torsion_ratio < math.inf:
        reach = np.minimum(reach, torsion_ratio * np.abs(kappa))
    return reach
