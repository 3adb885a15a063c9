"""The allowed node values (κ, τ): the one statement of Eq. (11)/(19)-(20) in the (κ, τ) plane.

Eq. (11), ``R0 = κ/(κ² + τ²) ≥ R_min``, is tested without division as ``κ² + τ² ≤ κ/R``
(Eq. 19 rearranged, docs/equations.md): the closed disk of centre (1/(2R), 0) and radius
1/(2R), with the relative slack :data:`EQ11_RTOL` so that κ = 1/R, τ = 0 passes. κ = 0
with τ ≠ 0 lies outside (R0 = 0, docs/manufacturing.md); a reversed bend (κ < 0) counts
by its size. Eq. (20) is the box of ``BendLimits.kappa_range`` / ``tau_range``.

* :func:`in_disk` (arrays or scalars; :data:`in_disk_kernel` compiled for numba kernels)
  and the τ caps :func:`tau_cap` (R given) and :data:`tau_reach_kernel` (1/R given, as the
  environment's action map holds it; :func:`fpro.geometry.reach.tau_reach` for arrays).
  The two caps round κ/R differently in the last bit, so each caller keeps its form.
* :func:`eq11_ok`, :func:`eq19_ok`, :func:`eq19_kappa_bounds`, :func:`eq20_ok`: the
  paper's rules point-wise, any (broadcastable) shape.
* :class:`NodeLimits`: box ∩ disk ∩ torsion cone, with the die bound folded into R or
  the κ range: the set the closure keeps its nodes in. The learning environment uses the
  paper's set (the Eq. 20 box and, with ``action_map="feasible"``, the disk; no cone).

Between two nodes the zero-slope Hermite profile (Eq. 17-18) moves κ and τ with the SAME
basis ``h(u) = 3u² − 2u³ ∈ [0, 1]``, so every sample is a convex combination of the two
node values and stays in any convex set that holds both nodes: nodes in the box ∩ disk
(∩ cone) give MVR = 0 at every sample. The cone |τ| ≤ ratio·|κ|
(``BendLimits.torsion_ratio_max``, default 2) cuts only the sliver of the disk near the
origin (κ < 1/(5 R) at ratio 2): on the disk's boundary R0 equals R, so a nearly straight
node there still puts the die at full offset (Eq. 8).

With bend reversal (``BendLimits.bend_reversal``) κ may be negative and the set is the
disk and its mirror image, which touch at the origin: no longer convex. A segment stays
inside when both nodes lie in the same disk, or when the segment passes through the
origin, i.e. τ = 0 where κ changes sign (:func:`fpro.geometry.hermite.crossing_tau`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from fpro.errors import InputError
from fpro.geometry.reach import tau_reach
from fpro.manufacturing.freebend import FloatArray, is_straight
from fpro.manufacturing.params import BendLimits, MachineParams

BoolArray = NDArray[np.bool_]

#: Relative slack of the Eq. (11) test for rounding, so that R0 = R_min exactly passes.
EQ11_RTOL = 1e-12
#: A projected node lands inside the disk of radius R (1 + PROJECT_RTOL), not on it.
PROJECT_RTOL = 1e-9


def in_disk(kappa: ArrayLike, tau: ArrayLike, radius: float, rtol: float = EQ11_RTOL) -> ArrayLike:
    """κ² + τ² ≤ κ/R (1 + rtol) (Eq. 11, 19) for κ ≥ 0 (pass |κ| for a reversed bend);
    arrays or scalars, no straight-point exception."""
    return kappa * kappa + tau * tau <= kappa / radius * (1.0 + rtol)


# numba caches a kernel by its own file: after editing these, clear the callers' caches.
#: :func:`in_disk` compiled for numba kernels (scalars).
in_disk_kernel = njit(cache=True, inline="always")(in_disk)
#: :func:`fpro.geometry.reach.tau_reach` compiled for numba kernels (scalars).
tau_reach_kernel = njit(cache=True, inline="always")(tau_reach)


def tau_cap(kappa: ArrayLike, radius: float, torsion_ratio: float | None = None,
            rtol: float = 0.0) -> FloatArray:  # fmt: skip
    """Largest |τ| at κ: sqrt(κ/R − κ²) of Eq. (19) (0 outside [0, 1/R]) for the radius
    R (1 + rtol), and with ``torsion_ratio`` at most that ratio·|κ| (1 − rtol)."""
    kappa = np.abs(np.asarray(kappa, dtype=np.float64))
    radius = radius * (1.0 + rtol)
    disk = np.sqrt(np.maximum(kappa / radius - kappa * kappa, 0.0))
    if torsion_ratio is None:
        return disk
    return np.minimum(disk, torsion_ratio * (1.0 - rtol) * kappa)


def eq11_ok(kappa: ArrayLike, tau: ArrayLike, R_min_mm: float) -> BoolArray:
    """Eq. (11), ``R0 ≥ R_min``, point-wise (any shape). Straight points pass; a negative
    κ (a reversed bend) counts by its size."""
    kappa = np.abs(np.asarray(kappa, dtype=np.float64))
    tau = np.asarray(tau, dtype=np.float64)
    return in_disk(kappa, tau, R_min_mm) | is_straight(kappa, tau)


def eq19_kappa_bounds(tau: ArrayLike, R_min_mm: float) -> tuple[FloatArray, FloatArray]:
    """Eq. (19): the κ range allowed at torsion τ; NaN where ``|τ| > 1/(2 R_min)``."""
    tau = np.asarray(tau, dtype=np.float64)
    disc = 1.0 - 4.0 * R_min_mm * R_min_mm * tau * tau
    root = np.sqrt(np.where(disc >= 0.0, disc, np.nan))
    upper = (1.0 + root) / (2.0 * R_min_mm)
    # lower * upper = tau^2 (Vieta): this form of the lower root has no cancellation at small tau
    return tau * tau / upper, upper


def eq19_ok(kappa: ArrayLike, tau: ArrayLike, R_min_mm: float) -> BoolArray:
    """Eq. (19) node bounds, point-wise (any shape); equivalent to Eq. (11) for nodes."""
    kappa = np.abs(np.asarray(kappa, dtype=np.float64))  # a reversed bend by its size
    tau = np.asarray(tau, dtype=np.float64)
    lo, hi = eq19_kappa_bounds(tau, R_min_mm)
    half = 0.5 / R_min_mm
    return (np.abs(tau) <= half) & (lo <= kappa) & (kappa <= hi)


def eq20_ok(kappa: ArrayLike, tau: ArrayLike, limits: BendLimits) -> BoolArray:
    """Relaxed node bounds (Eq. 20): κ and τ inside ``limits.kappa_range``/``tau_range``.

    With the default ranges this is ``0 ≤ κ ≤ 1/R_min`` and ``|τ| ≤ 1/(2 R_min)``, which
    contains the set of Eq. (19).
    """
    kappa = np.asarray(kappa, dtype=np.float64)
    if limits.bend_reversal:
        kappa = np.abs(kappa)
    tau = np.asarray(tau, dtype=np.float64)
    (k_lo, k_hi), (t_lo, t_hi) = limits.kappa_range, limits.tau_range
    return (k_lo <= kappa) & (kappa <= k_hi) & (t_lo <= tau) & (tau <= t_hi)


@dataclass(frozen=True)
class NodeLimits:
    """The convex set of allowed node values: box (Eq. 20 / ranges) ∩ disk (Eq. 19) ∩ cone.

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
        """The set of ``limits`` (cone included); with ``machine``, its die bound too."""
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
        """Largest |τ| at κ (:func:`tau_cap` with this set's radius and cone)."""
        return tau_cap(kappa, self.radius_mm, self.torsion_ratio, rtol)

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

    def node_ok(self, kappa: FloatArray, tau: FloatArray, rtol: float = EQ11_RTOL) -> BoolArray:
        """Point-wise: inside the box, the cone and the disk of Eq. (19) (rounding slack rtol)."""
        kappa = np.asarray(kappa, dtype=np.float64)
        tau = np.asarray(tau, dtype=np.float64)
        slack = 1.0 + rtol
        in_box = ((kappa >= self.kappa_min * slack) & (kappa <= self.kappa_max * slack)
                  & (tau >= self.tau_min * slack) & (tau <= self.tau_max * slack))
        in_cone = np.abs(tau) <= self.torsion_ratio * np.abs(kappa) * slack
        return in_box & in_cone & in_disk(np.abs(kappa), tau, self.radius_mm, rtol)
