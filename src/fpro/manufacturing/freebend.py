"""Die trajectory of the free-bending machine from a pipe's κ(s), τ(s) (Eq. 7-10).

Each sample point i is treated as a circular-helix microelement of base radius
``R0 = κ/(κ²+τ²)`` and lead ``P0 = 2πτ/(κ²+τ²)`` (Eq. 7, restored in docs/equations.md). The die
then tilts by ``α_A = arcsin(k·A0/R)`` and shifts by ``U_y = R(1 − cos α_A)`` (Eq. 8), while
the whole die rotates about the feed axis by the accumulated ``Σ α_z`` (Eq. 9), where
``α_z^i = 2π d^i P0^i / ((2π R0^i)² + (P0^i)²) = τ_i d^i`` (docs/equations.md, Eq. 4 and 8).

Conventions settled here (docs/equations.md lists the ambiguities):

* ``R`` in Eq. (8) is ``R0`` for ``radius_form="helix"`` (the paper) and the bending radius
  ``1/κ`` for ``radius_form="bending"``; both are equal for planar arcs (τ = 0).
* A straight point (κ = τ = 0, up to rounding: :data:`STRAIGHT_TOL`) is no bend:
  ``R0 = ∞``, ``P0 = 0``, ``α_A = 0``, ``U_y = 0``.
  ``κ = 0`` with ``τ ≠ 0`` has ``R0 = 0`` (helix form): the die bound fails there.
* Radii are handled through their inverses, ``1/R``, so that neither case divides by zero;
  ``U_y`` is evaluated as ``k·A0·tan(α_A/2)``, which equals ``R(1 − cos α_A)`` when
  ``sin α_A = k·A0/R`` and stays exact as ``R → ∞``.
* Times follow Eq. (10) with its index typo fixed (docs/equations.md, Eq. 10):
  ``t_i = R_1 α_A^1 / v_z + Σ_{j≤i} d_j / v_z`` with ``d_1 = 0``. The stage-1 transition
  length ``R_1 α_A^1`` is evaluated as ``k·A0 · α_A^1 / sin α_A^1``, which tends to ``k·A0``
  as ``R_1 → ∞``: a straight first point starts at ``t_1 = k·A0 / v_z``. The die is at rest
  over that lead-in either way (its pose 1 is the rest pose), and t_1 stays continuous in κ_1.
* The feed axis ``Z`` is the pusher travel since the program start, ``z_i = v_z t_i``: the
  arc length ``s_i − s_1`` plus the stage-1 transition length.
* Where the die bound ``k·A0/R ≤ 1`` fails, Eq. (8) has no arcsin. By default that raises
  :class:`DieLimitError`; with ``on_die_violation="clip"`` the ratio saturates at 1
  (``α_A = 90°``, ``U_y = k·A0``) so that a flagged program can still be inspected.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fpro.errors import InputError
from fpro.manufacturing.params import MachineParams, RadiusForm

FloatArray = NDArray[np.float64]
DieViolationPolicy = Literal["raise", "clip"]

#: κ and τ this close to zero (1/mm; a radius of 1e12 mm) are rounding noise of a sampled
#: profile: a point with κ² + τ² ≤ STRAIGHT_TOL² is straight, and κ ≥ -STRAIGHT_TOL is 0.
STRAIGHT_TOL = 1e-12
#: Below this curvature (1/mm; a bending radius over 1e9 mm, under 1 µm off straight per
#: metre) the die sees a straight tube: the helix form's R0 = κ/(κ²+τ²) there is the
#: radius of a helix whose pitch P0 ≈ 2π/τ is kilometres long (κ = R_min τ² gives
#: R0 = R_min at any tiny τ) and would tilt the die to a full bend (docs/manufacturing.md).
DIE_STRAIGHT_KAPPA = 1e-9


class DieLimitError(InputError):
    """The die-size bound ``k·A0/R ≤ 1`` fails at some sample point (Eq. 8 has no arcsin)."""


@dataclass(frozen=True)
class DieTrajectory:
    """Die mapping of one sampled pipe (Eq. 7-10); all arrays have shape ``(n,)``.

    Lengths in mm, angles in radians, times in s. ``kappa`` is the curvature actually fed
    to the mapping (after any springback scaling by the caller).
    """

    s: FloatArray  #: arc length of each sample, mm
    d: FloatArray  #: distance to the previous sample, ``d[0] = 0`` (Eq. 8)
    kappa: FloatArray  #: curvature fed to the mapping, 1/mm
    tau: FloatArray  #: torsion, 1/mm
    R0: FloatArray  #: helix base radius (Eq. 7), ``inf`` at straight points
    P0: FloatArray  #: helix lead (Eq. 7), 0 at straight points
    radius: FloatArray  #: radius R used in α_A (R0 or 1/κ per ``radius_form``)
    die_ratio: FloatArray  #: k·A0/R (``inf`` where R = 0); the die bound is ``≤ 1``
    alpha_A: FloatArray  #: die tilt α_A (Eq. 8)
    U_y: FloatArray  #: die offset U_y (Eq. 8), mm
    alpha_z: FloatArray  #: rotation increment α_z = τ·d (Eq. 8)
    phi_z: FloatArray  #: accumulated rotation Σ_{j≤i} α_z^j (Eq. 9)
    P_x: FloatArray  #: X axis, mm (Eq. 9)
    P_y: FloatArray  #: Y axis, mm (Eq. 9)
    phi_A: FloatArray  #: A axis, rad (Eq. 9)
    phi_B: FloatArray  #: B axis, rad (Eq. 9)
    t: FloatArray  #: time at which sample i reaches the die, s (Eq. 10)
    z: FloatArray  #: pusher travel Z = v_z t, mm
    radius_form: RadiusForm

    @property
    def die_ok(self) -> NDArray[np.bool_]:
        """Mask of the samples that satisfy the die-size bound ``k·A0/R ≤ 1``."""
        return self.die_ratio <= 1.0


def is_straight(kappa: ArrayLike, tau: ArrayLike) -> NDArray[np.bool_]:
    """Mask of straight points, ``κ² + τ² ≤ STRAIGHT_TOL²`` (any broadcastable shape)."""
    kappa = np.asarray(kappa, dtype=np.float64)
    tau = np.asarray(tau, dtype=np.float64)
    return kappa * kappa + tau * tau <= STRAIGHT_TOL * STRAIGHT_TOL


def helix_microelement(kappa: ArrayLike, tau: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Base radius R0 and lead P0 of the helix microelement at each point (Eq. 7).

    Any (broadcastable) shape. Straight points (κ = τ = 0) get ``R0 = inf`` and ``P0 = 0``.
    """
    kappa = np.abs(np.asarray(kappa, dtype=np.float64))
    tau = np.asarray(tau, dtype=np.float64)
    k2t2 = kappa * kappa + tau * tau
    bent = ~is_straight(kappa, tau)
    safe = np.where(bent, k2t2, 1.0)
    R0 = np.where(bent, kappa / safe, np.inf)
    P0 = np.where(bent, 2.0 * np.pi * tau / safe, 0.0)
    return R0, P0


def inverse_radius(kappa: ArrayLike, tau: ArrayLike, form: RadiusForm) -> FloatArray:
    """``1/R`` of Eq. (8): ``(κ²+τ²)/κ`` (helix, ``inf`` for κ = 0 < |τ|) or ``κ`` (bending).

    Any (broadcastable) shape; 0 at straight points. In the helix form a curvature
    ``0 < |κ| ≤ DIE_STRAIGHT_KAPPA`` takes the bending radius 1/κ: the tube is straight to
    well under a micrometre per metre whatever its (tiny) torsion.
    """
    kappa = np.abs(np.asarray(kappa, dtype=np.float64))
    tau = np.asarray(tau, dtype=np.float64)
    straight = is_straight(kappa, tau)
    if form == "bending":
        return np.where(straight, 0.0, kappa)
    k2t2 = kappa * kappa + tau * tau
    with np.errstate(over="ignore"):  # tiny κ with torsion: 1/R0 -> inf, as it should
        inv = np.where(kappa > 0.0, k2t2 / np.where(kappa > 0.0, kappa, 1.0), np.inf)
    inv = np.where((kappa > 0.0) & (kappa <= DIE_STRAIGHT_KAPPA), kappa, inv)
    return np.where(straight, 0.0, inv)


def die_ratio(kappa: ArrayLike, tau: ArrayLike, params: MachineParams) -> FloatArray:
    """``k·A0/R`` at each point (any shape); the die-size bound is ``die_ratio ≤ 1``."""
    with np.errstate(over="ignore"):  # R -> 0: the ratio is (rightly) inf
        return params.k * params.A0_mm * inverse_radius(kappa, tau, params.radius_form)


def _as_profile(name: str, values: ArrayLike, n: int | None) -> FloatArray:
    arr = np.asarray(values, dtype=np.float64)
    if arr.ndim != 1:
        raise InputError("must be a 1-D array of samples", field=name, value=arr.shape)
    if n is not None and arr.shape[0] != n:
        raise InputError(f"must have as many samples as s ({n})", field=name, value=arr.shape[0])
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise InputError("must be finite", field=f"{name}[{bad[0]}]", value=float(arr[bad[0]]))
    return arr


def validate_profile(
    s: ArrayLike, kappa: ArrayLike, tau: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Check one sampled profile: 1-D, finite, s strictly increasing, n ≥ 2.

    A negative κ is a reversed bend (the die on the other side of its centre, bend
    reversal in docs/manufacturing.md). Raises :class:`InputError` naming the first
    offending sample.
    """
    s = _as_profile("s", s, None)
    if s.shape[0] < 2:
        raise InputError("needs at least 2 samples", field="s", value=s.shape[0])
    kappa = _as_profile("kappa", kappa, s.shape[0])
    tau = _as_profile("tau", tau, s.shape[0])
    step = np.flatnonzero(np.diff(s) <= 0.0)
    if step.size:
        i = int(step[0]) + 1
        raise InputError("must be strictly increasing", field=f"s[{i}]", value=float(s[i]))
    return s, kappa, tau


def _die_error(s: FloatArray, ratio: FloatArray, params: MachineParams) -> DieLimitError:
    bad = np.flatnonzero(~(ratio <= 1.0))
    worst = int(bad[np.argmax(ratio[bad])])
    return DieLimitError(
        f"die-size bound k*A0/R <= 1 fails (Eq. 8 has no arcsin) at {bad.size} of {s.size} "
        f"samples, s = {s[bad[0]]:.3f}..{s[bad[-1]]:.3f} mm, worst k*A0/R = {ratio[worst]:.6g} "
        f"at s = {s[worst]:.3f} mm (k = {params.k:g}, A0 = {params.A0_mm:g} mm, radius form "
        f"{params.radius_form}); reduce the curvature or pass --allow-violations",
        field=f"k*A0/R at s = {s[bad[0]]:.3f} mm",
        value=float(round(ratio[bad[0]], 6)),
    )


def die_trajectory(
    s: ArrayLike,
    kappa: ArrayLike,
    tau: ArrayLike,
    params: MachineParams,
    *,
    on_die_violation: DieViolationPolicy = "raise",
) -> DieTrajectory:
    """Map a sampled profile κ(s), τ(s) to the bending-die trajectory (Eq. 7-10).

    ``s``, ``kappa``, ``tau``: shape ``(n,)``, ``n ≥ 2``, s strictly increasing, κ ≥ 0.
    ``on_die_violation``: ``"raise"`` (default) raises :class:`DieLimitError` where
    ``k·A0/R > 1``; ``"clip"`` saturates the ratio at 1 there (see the module docstring).
    """
    s, kappa, tau = validate_profile(s, kappa, tau)
    for name in ("k", "A0_mm", "v_z_mm_s"):
        value = getattr(params, name)
        if not np.isfinite(value):
            raise InputError("must be finite", field=name, value=value)
    R0, P0 = helix_microelement(kappa, tau)
    kA0 = params.k * params.A0_mm
    ratio = die_ratio(kappa, tau, params)
    if on_die_violation == "raise" and not np.all(ratio <= 1.0):
        raise _die_error(s, ratio, params)
    ratio_used = np.minimum(ratio, 1.0)
    # Eq. (8); a reversed bend (κ < 0) tilts the die the other way through its centre
    alpha_A = np.where(kappa < 0.0, -1.0, 1.0) * np.arcsin(ratio_used)
    U_y = kA0 * np.tan(0.5 * alpha_A)  # Eq. (8): R(1 - cos α_A) with sin α_A = k A0 / R
    d = np.concatenate(([0.0], np.diff(s)))  # d^1 = 0 (Eq. 8)
    alpha_z = tau * d  # Eq. (8) = 2π d P0 / ((2π R0)² + P0²), docs/equations.md
    phi_z = np.cumsum(alpha_z)
    sin_z, cos_z = np.sin(phi_z), np.cos(phi_z)
    # Stage-1 transition length R_1 α_A^1 = k A0 α/sin α (limit k A0 for a straight point).
    a1 = abs(alpha_A[0])
    lead_in = kA0 * (a1 / np.sin(a1) if a1 > 0.0 else 1.0)
    z = lead_in + (s - s[0])  # pusher travel
    with np.errstate(divide="ignore"):
        radius = kA0 / ratio  # inf at straight points, 0 where 1/R = inf
    return DieTrajectory(
        s=s,
        d=d,
        kappa=kappa,
        tau=tau,
        R0=R0,
        P0=P0,
        radius=radius,
        die_ratio=ratio,
        alpha_A=alpha_A,
        U_y=U_y,
        alpha_z=alpha_z,
        phi_z=phi_z,
        P_x=U_y * sin_z,  # Eq. (9)
        P_y=U_y * cos_z,
        phi_A=-alpha_A * cos_z,
        phi_B=alpha_A * sin_z,
        t=z / params.v_z_mm_s,  # Eq. (10), index typo fixed (docs/equations.md)
        z=z,
        radius_form=params.radius_form,
    )
