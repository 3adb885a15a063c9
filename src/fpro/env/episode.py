"""A finished episode as a pipe: ``PipePath`` plus the paper's metrics (Section 4.2-4.3).

The path holds the agent's nodes (s_0 = 0 with kappa = tau = 0 at the start port, then
one node per action) and the start pose with the agent's theta (Eq. 23). A successful
episode ends with the straight lead-out along the end tangent to the target port
(Section 3.3.3); a Hermite path cannot hold that jump of kappa to 0, so it is kept
beside the path (``lead_out_mm``) and counted in the metrics:

- ``pl_mm``: pipe length PL, path length plus lead-out;
- ``cfi``: collision-free indicator, no centre-line sample (path and lead-out, at
  ``spacing``) closer than diameter/2 + clearance to an obstacle;
- ``mvr_percent``: MVR, percent of those samples breaking Eq. (11) or the die bound
  (``fpro.manufacturing.constraints``; lead-out samples are straight and pass);
- ``l_align``: Eq. (32) at the end of the path (before the lead-out);
- ``end_position_error_mm`` and ``end_angle_error_deg``: the pipe's end (after the
  lead-out) against the target port position and T_tar.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from fpro.env.reward import alignment_loss, angle_between
from fpro.env.task import RoutingTask
from fpro.geometry.path import PipePath, StartPose
from fpro.manufacturing.constraints import mvr_violations

#: Centre-line sample spacing of the metrics, mm.
METRIC_SPACING_MM = 1.0


@dataclass(frozen=True)
class EpisodeResult:
    """One finished episode: the pipe, its straight lead-out and its metrics."""

    path: PipePath
    lead_out_mm: float
    metrics: dict[str, Any]

    @property
    def end_position(self) -> np.ndarray:
        """End of the pipe after the lead-out (mm)."""
        return self.path.end_position + self.lead_out_mm * self.path.end_tangent

    def lead_out_points(self, spacing: float = METRIC_SPACING_MM) -> np.ndarray:
        """(M, 3) samples of the lead-out after the path's end (empty without one)."""
        return _lead_out_points(self.path, self.lead_out_mm, spacing)


def _lead_out_points(path: PipePath, length: float, spacing: float) -> np.ndarray:
    if length <= 0.0:
        return np.empty((0, 3))
    m = max(1, math.ceil(length / spacing))
    u = np.arange(1, m + 1) / m
    return path.end_position + (length * u)[:, None] * path.end_tangent


def episode_result(
    task: RoutingTask,
    field: Any,
    *,
    s: np.ndarray,
    kappa: np.ndarray,
    tau: np.ndarray,
    theta: float,
    lead_out_mm: float,
    success: bool,
    episode_return: float,
    s_max_mm: float,
    spacing: float = METRIC_SPACING_MM,
) -> EpisodeResult:
    """Build the pipe of one episode from its nodes and measure it (module docstring)."""
    path = PipePath(
        nodes_s=np.array(s, float),
        nodes_kappa=np.array(kappa, float),
        nodes_tau=np.array(tau, float),
        start=StartPose.from_frame(task.start_position, task.start_frame),
        diameter=task.diameter,
        name=task.name,
        theta=float(theta),
    )
    return EpisodeResult(path, float(lead_out_mm), path_metrics(
        path, task, field, lead_out_mm=lead_out_mm, spacing=spacing, s_max_mm=s_max_mm,
        extra={"success": bool(success), "steps": len(s) - 1, "return": float(episode_return)},
    ))  # fmt: skip


def path_metrics(
    path: PipePath,
    task: RoutingTask,
    field: Any,
    *,
    lead_out_mm: float,
    s_max_mm: float,
    spacing: float = METRIC_SPACING_MM,
    extra: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """PL, CFI, MVR, l_align and the end errors of ``path`` plus its lead-out."""
    samples = path.sample(spacing)
    lead = _lead_out_points(path, lead_out_mm, spacing)
    points = np.concatenate([samples.xyz, lead])
    hit = np.asarray(field.collides(points, task.collision_radius))
    bad = mvr_violations(samples.kappa, samples.tau, task.limits, task.machine)
    end_t = samples.tangent[-1]
    end = samples.xyz[-1] + lead_out_mm * end_t
    metrics: dict[str, Any] = {
        "pl_mm": path.length + lead_out_mm,
        "cfi": not bool(hit.any()),
        "mvr_percent": 100.0 * float(bad.sum()) / len(points),
        "l_align": float(alignment_loss(
            samples.xyz[-1], end_t, task.target_position, task.target_tangent, s_max_mm
        )),
        "end_position_error_mm": float(np.linalg.norm(end - task.target_position)),
        "end_angle_error_deg": math.degrees(float(angle_between(end_t, task.target_tangent))),
    }  # fmt: skip
    metrics.update(extra or {})
    return metrics
