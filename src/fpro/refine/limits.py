"""Node bounds of the closure: Eq. (11)/(19) as a disk, Eq. (20) as a box, the die bound.

Eq. (19) says a node (κ, τ) is manufacturable iff ``κ² − κ/R + τ² ≤ 0``: the closed disk
of centre (1/(2R), 0) and radius 1/(2R) in the (κ, τ) plane. Between two nodes the
zero-slope Hermite profile (Eq. 17-18) moves κ and τ with the SAME basis
``h(u) = 3u² − 2u³ ∈ [0, 1]``, so every sample is a convex combination of the two node
values and stays in any convex set that holds both nodes. Disk ∩ box is convex, hence
nodes inside it give MVR = 0 at every sample (the final check still measures it).
κ = 0 with τ ≠ 0 lies outside the disk (R0 = 0, docs/manufacturing.md). The closure
also keeps |τ| ≤ ratio·|κ| (``BendLimits.torsion_ratio_max``, default 2), a convex cone
that cuts only the sliver of the disk near the origin (κ < 1/(5 R) at ratio 2): on the
disk's boundary the helix radius R0 = κ/(κ² + τ²) equals R, so a nearly straight node
there still puts the die at full offset (Eq. 8), and the die swung between its centre
and full offset wherever the optimiser left such nodes on straights.

With bend reversal (``BendLimits.bend_reversal``) κ may be negative and the set is the
disk and its mirror image, which touch at the origin: no longer convex. A segment stays
inside when both nodes lie in the same disk, or when the segment passes through the
origin, i.e. τ = 0 where κ changes sign (:func:`fpro.geometry.hermite.crossing_tau`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fpro.errors import InputError
from fpro.manufacturing.params import BendLimits, MachineParams

FloatArray = NDArray[np.float64]

#: A projected node lands inside the disk of radius R (1 + PROJECT_RTOL), not on it.
PROJECT_RTOL = 1e-9


@dataclass(frozen=True)
class NodeLimits:
    """The convex set of allowed node values: box (Eq. 20 / ranges) ∩ disk (Eq. 19).

    ``radius_mm`` is the smallest helix radius R0 allowed: R_min (Eq. 11), raised to the
    die bound k·A0 when a machine with the paper's helix radius form is given (Section 2,
    k·A0/R0 ≤ 1). With the bending-radius form the die bound caps κ ≤ 1/(k·A0) instead.
    """

    radius_mm: float
    kappa_max: float
    tau_min: float
    tau_max: float
    reversal: bool = False  #: κ may take either sign (|κ| ≤ kappa_max)
    #: |τ| ≤ torsion_ratio·|κ| (``BendLimits.torsion_ratio_max``): a cone, convex like the disk
    torsion_ratio: float = float("inf")

    @property
    def kappa_min(self) -> float:
        """The smallest κ allowed: -kappa_max with bend reversal, else 0."""
        return -self.kappa_max if self.reversal else 0.0

    @classmethod
    def from_limits(cls, limits: BendLimits, machine: MachineParams | None = None) -> NodeLimits:
        k_lo, k_hi = limits.kappa_range
        t_lo, t_hi = limits.tau_range
        if k_lo > 0.0:
            raise InputError("must start at 0: the closure ends with kappa = 0 at both ports",
                             field="limits.kappa_range", value=limits.kappa_range)
        if not t_lo <= 0.0 <= t_hi:
            raise InputError("must contain 0: the closure ends with tau = 0 at both ports",
                             field="limits.tau_range", value=limits.tau_range)
        radius = limits.R_min_mm
        kappa_max = min(k_hi, 1.0 / radius)
        if machine is not None:
            die = machine.k * machine.A0_mm
            if machine.radius_form == "helix":
                radius = max(radius, die)
                kappa_max = min(kappa_max, 1.0 / radius)
            else:
                kappa_max = min(kappa_max, 1.0 / die)
        half = 0.5 / radius
        return cls(radius, kappa_max, max(t_lo, -half), min(t_hi, half), limits.bend_reversal,
                   limits.torsion_ratio_max)

    def tau_cap(self, kappa: FloatArray, rtol: float = 0.0) -> FloatArray:
        """Largest |τ| at κ: sqrt(κ/R − κ²) of Eq. (19) (0 outside [0, 1/R]) for the
        radius R (1 + rtol), and at most ``torsion_ratio``·|κ| (1 − rtol)."""
        kappa = np.abs(np.asarray(kappa, dtype=np.float64))
        radius = self.radius_mm * (1.0 + rtol)
        disk = np.sqrt(np.maximum(kappa / radius - kappa * kappa, 0.0))
        return np.minimum(disk, self.torsion_ratio * (1.0 - rtol) * kappa)

    def project(self, kappa: FloatArray, tau: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Clip κ to the box, then τ to the box and to the disk at that κ (copies); a node
        outside lands just inside (R (1 + PROJECT_RTOL)), so rounding cannot break Eq. 19."""
        kappa = np.clip(np.asarray(kappa, dtype=np.float64), self.kappa_min, self.kappa_max)
        tau = np.asarray(tau, dtype=np.float64)
        cap = np.where(self.node_ok(kappa, tau, rtol=0.0), np.abs(tau),
                       self.tau_cap(kappa, PROJECT_RTOL))
        tau = np.clip(np.asarray(tau, dtype=np.float64), np.maximum(self.tau_min, -cap),
                      np.minimum(self.tau_max, cap))
        return kappa, tau

    def node_ok(self, kappa: FloatArray, tau: FloatArray, rtol: float = 1e-12) -> NDArray[np.bool_]:
        """Point-wise: inside the box and inside the disk of Eq. (19) (rounding slack rtol)."""
        kappa = np.asarray(kappa, dtype=np.float64)
        tau = np.asarray(tau, dtype=np.float64)
        slack = 1.0 + rtol
        in_box = ((kappa >= self.kappa_min * slack) & (kappa <= self.kappa_max * slack)
                  & (tau >= self.tau_min * slack) & (tau <= self.tau_max * slack))
        in_cone = np.abs(tau) <= self.torsion_ratio * np.abs(kappa) * slack
        return in_box & in_cone & (kappa * kappa + tau * tau <= np.abs(kappa) / self.radius_mm
                                   * slack)
