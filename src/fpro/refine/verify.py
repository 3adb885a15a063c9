"""Strict verification of a closed pipe on the fine sampling: the only judge of ``closed``.

Every requirement of the closure (docs/refinement.md) is measured on
``path.sample(verify_spacing_mm)``, independently of how the optimiser saw the pipe:
end position and tangent against the port (Eq. 14), clearance of every sample (the
field's signed distance minus the pipe's collision radius), MVR (Eq. 11 and, with a
machine, the die bound), the node ranges (Eq. 19-20) and κ = τ = 0 at the first node,
where the lead-out starts and at the last node.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fpro.geometry.path import PipePath
from fpro.manufacturing.constraints import mvr_percent
from fpro.manufacturing.feasible import NodeLimits, eq11_ok
from fpro.manufacturing.params import BendLimits, MachineParams
from fpro.refine.config import ClosureConfig
from fpro.refine.protocols import DistanceField

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Check:
    """Measured errors of one candidate pipe and the requirements it breaks."""

    end_position_error_mm: float
    end_angle_error_deg: float
    min_clearance_mm: float
    mvr_percent: float
    problems: tuple[str, ...]
    score: float  #: 0 when closed; otherwise the sum of normalised excesses (lower is better)

    @property
    def closed(self) -> bool:
        return not self.problems


def angle_deg(a: FloatArray, b: FloatArray) -> float:
    """Angle between two vectors in degrees (atan2 form: accurate near 0)."""
    return math.degrees(math.atan2(float(np.linalg.norm(np.cross(a, b))), float(a @ b)))


def verify(
    path: PipePath,
    target_position: FloatArray,
    target_tangent: FloatArray,
    field: DistanceField,
    clearance_radius: float,
    bend_limits: BendLimits,
    node_limits: NodeLimits,
    machine: MachineParams | None,
    config: ClosureConfig,
) -> Check:
    """Measure ``path`` against every closure requirement (module doc)."""
    smp = path.sample(config.verify_spacing_mm, config.method)
    pos_err = float(np.linalg.norm(smp.xyz[-1] - target_position))
    ang_err = angle_deg(smp.tangent[-1], target_tangent)
    dist = np.asarray(field.distance(np.ascontiguousarray(smp.xyz)), dtype=np.float64)
    min_clear = float(dist.min()) - clearance_radius
    if machine is None:
        mvr = float(100.0 * np.mean(~eq11_ok(smp.kappa, smp.tau, bend_limits.R_min_mm)))
    else:
        mvr = float(mvr_percent(smp.kappa, smp.tau, bend_limits, machine))
    s, kappa, tau = path.nodes
    bad_nodes = np.flatnonzero(~node_limits.node_ok(kappa, tau))
    ends = (0, s.size - 2, s.size - 1)
    bent_ends = [i for i in ends if kappa[i] != 0.0 or tau[i] != 0.0]

    problems: list[str] = []
    score = 0.0
    if pos_err > config.position_tol_mm:
        problems.append(f"end misses the port by {pos_err:.3f} mm "
                        f"(tolerance {config.position_tol_mm:g} mm)")
        score += pos_err / config.position_tol_mm - 1.0
    if ang_err > config.angle_tol_deg:
        problems.append(f"end tangent is {ang_err:.3f} deg off the port axis "
                        f"(tolerance {config.angle_tol_deg:g} deg)")
        score += ang_err / config.angle_tol_deg - 1.0
    if min_clear < config.safety_margin_mm:
        what = "tube collides" if min_clear < 0.0 else "tube inside the safety margin"
        problems.append(f"{what}: clearance {min_clear:.3f} mm (needs "
                        f"{config.safety_margin_mm:g} mm)")
        score += (config.safety_margin_mm - min_clear) / config.position_tol_mm
    if mvr > 0.0:
        problems.append(f"MVR {mvr:.3g} % (Eq. 11)")
        score += mvr
    if bad_nodes.size:
        problems.append(f"{bad_nodes.size} node(s) outside the kappa/tau ranges or Eq. 19, "
                        f"first nodes[{bad_nodes[0]}]")
        score += float(bad_nodes.size)
    if bent_ends:
        problems.append(f"kappa, tau not zero at node(s) {bent_ends}")
        score += float(len(bent_ends))
    return Check(pos_err, ang_err, min_clear, mvr, tuple(problems), score)
