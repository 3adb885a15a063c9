"""The paper's route metrics for Cartesian curves, measured as FPRO's (Section 4.2-4.3).

Same spacing (1 mm, ``fpro.env.episode.METRIC_SPACING_MM``), same collision test
(``field.collides`` at diameter/2 + clearance), same MVR rules (Eq. 11 and the die bound,
``fpro.manufacturing.constraints.mvr_violations``), same l_align (Eq. 32) and end errors as
``fpro.env.episode.path_metrics``, applied to samples of any centre line with analytic
curvature and torsion.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from fpro.env.reward import alignment_loss, angle_between
from fpro.env.task import RoutingTask
from fpro.manufacturing.constraints import mvr_violations


def centreline_metrics(
    s: np.ndarray,
    xyz: np.ndarray,
    tangent: np.ndarray,
    kappa: np.ndarray,
    tau: np.ndarray,
    task: RoutingTask,
    field: Any,
    s_max_mm: float,
) -> dict[str, Any]:
    """PL, CFI, MVR, l_align, end errors and success of a sampled centre line.

    ``success``: collision-free and ending in the target port (within 1e-6 mm and 1e-6
    degrees; the Cartesian routes close exactly by construction).
    """
    hit = np.asarray(field.collides(xyz, task.collision_radius))
    bad = mvr_violations(kappa, tau, task.limits, task.machine)
    end_error = float(np.linalg.norm(xyz[-1] - task.target_position))
    angle_error = math.degrees(float(angle_between(tangent[-1], task.target_tangent)))
    cfi = not bool(hit.any())
    return {
        "pl_mm": float(s[-1]),
        "cfi": cfi,
        "mvr_percent": 100.0 * float(bad.sum()) / len(s),
        "l_align": float(alignment_loss(
            xyz[-1], tangent[-1], task.target_position, task.target_tangent, s_max_mm
        )),
        "end_position_error_mm": end_error,
        "end_angle_error_deg": angle_error,
        "success": cfi and end_error < 1e-6 and angle_error < 1e-6,
        "max_kappa_per_mm": float(np.max(kappa)),
        "max_abs_tau_per_mm": float(np.max(np.abs(tau))),
    }  # fmt: skip
