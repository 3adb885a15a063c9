"""κ(s), τ(s) of one pipe with the Eq. (19) limit along it, for the small multiples of both
renderers (one panel per pipe, Fig. 7-8).

Eq. (19) bounds κ by the torsion at the same point (``fpro.manufacturing.feasible
.eq19_kappa_bounds``, the allowed set κ² + τ² ≤ κ/R_min of Eq. 11): a panel draws that κ
range at the pipe's own τ(s), so a profile is manufacturable where κ(s) stays inside it, and
the torsion bound |τ| ≤ 1/(2 R_min) beside it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fpro.geometry.path import PipePath
from fpro.manufacturing.feasible import eq19_kappa_bounds
from fpro.manufacturing.params import BendLimits
from fpro.report.model import profile_samples

#: Panels per row of the small multiples.
MAX_COLUMNS = 4


@dataclass(frozen=True)
class Profile:
    """Samples of κ(s), τ(s) (1/mm), the Hermite nodes, and the Eq. (19) κ range at each
    sample's τ (NaN where |τ| > 1/(2 R_min), where no κ is allowed)."""

    s: NDArray[np.float64]
    kappa: NDArray[np.float64]
    tau: NDArray[np.float64]
    nodes_s: NDArray[np.float64]
    nodes_kappa: NDArray[np.float64]
    nodes_tau: NDArray[np.float64]
    kappa_low: NDArray[np.float64]
    kappa_high: NDArray[np.float64]
    tau_max: float


def profile(path: PipePath, limits: BendLimits) -> Profile:
    """The panel of ``path``; with bend reversal the κ range is mirrored where κ < 0."""
    smp = profile_samples(path)
    low, high = eq19_kappa_bounds(smp.tau, limits.R_min_mm)
    if limits.bend_reversal:
        sign = np.where(smp.kappa < 0.0, -1.0, 1.0)
        low, high = np.minimum(sign * low, sign * high), np.maximum(sign * low, sign * high)
    return Profile(smp.s, smp.kappa, smp.tau, np.asarray(path.nodes_s),
                   np.asarray(path.nodes_kappa), np.asarray(path.nodes_tau), low, high,
                   0.5 / limits.R_min_mm)


def grid_shape(n: int, max_columns: int = MAX_COLUMNS) -> tuple[int, int]:
    """(rows, columns) of ``n`` panels, at most ``max_columns`` per row."""
    cols = max(1, min(n, max_columns))
    return -(-n // cols), cols
