"""NURBS curves with analytic derivatives, curvature and torsion (the Cartesian routers).

A NURBS curve of degree p is C(u) = A(u) / w(u) with A = sum N_i,p(u) w_i P_i and
w = sum N_i,p(u) w_i. The B-spline basis and its derivatives come from
``scipy.interpolate.BSpline`` (identity coefficients give the basis matrix); the rational
derivatives follow from the quotient rule (Piegl & Tiller, The NURBS Book, Eq. 4.8):
C^(k) = (A^(k) - sum_{i=1..k} binom(k, i) w^(i) C^(k-i)) / w. Curvature and torsion are the
standard formulas for any parameterisation, kappa = |C' x C''| / |C'|^3 and
tau = (C' x C'') . C''' / |C' x C''|^2, so MVR (Eq. 11) is measured on the same quantities
as for FPRO's Frenet paths (``fpro.manufacturing.constraints``).

Everything is vectorised: the batch helpers take control points (B, n, 3) and weights
(B, n) and a precomputed basis (order + 1, m, n) at m fixed parameters.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.polynomial.legendre import leggauss
from scipy.interpolate import BSpline

from fpro.errors import InputError

#: Below this curvature (1/mm, a radius of 1e10 mm) C' x C'' is rounding noise and the
#: torsion formula 0/0: tau is reported as 0 there (a straight stretch has no torsion).
KAPPA_STRAIGHT = 1e-10
#: Gauss-Legendre points per sub-interval of the arc-length integral.
_GAUSS_POINTS = 5
_GAUSS_X, _GAUSS_W = leggauss(_GAUSS_POINTS)
#: Sub-intervals of the arc-length table are at most this long (mm, from the control
#: polygon): the Newton inversion s -> u then starts within one short, smooth piece.
_TABLE_STEP_MM = 2.0
_NEWTON_ITERATIONS = 4


def clamped_uniform_knots(n_ctrl: int, degree: int) -> np.ndarray:
    """Clamped (open) uniform knots on [0, n_ctrl - degree]: the curve starts at the first
    control point tangent to P1 - P0 and ends at the last tangent to P_n-1 - P_n-2."""
    if degree < 1 or n_ctrl < degree + 1:
        raise InputError(
            f"needs at least degree + 1 = {degree + 1} control points", field="control_points",
            value=n_ctrl,
        )  # fmt: skip
    inner = np.arange(n_ctrl - degree + 1, dtype=np.float64)
    return np.concatenate([np.zeros(degree), inner, np.full(degree, inner[-1])])


def basis_matrices(knots: np.ndarray, degree: int, u: np.ndarray, order: int = 3) -> np.ndarray:
    """(order + 1, m, n) values of the basis N_i,p and its first ``order`` derivatives at u."""
    n = len(knots) - degree - 1
    spline = BSpline(knots, np.eye(n), degree, extrapolate=False)
    u = np.asarray(u, dtype=np.float64)
    out = np.empty((order + 1, u.size, n))
    for d in range(order + 1):
        out[d] = np.nan_to_num(spline(u, nu=d)) if d <= degree else 0.0
    return out


def homogeneous(points: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """(..., n, 4) homogeneous control points [w P, w]."""
    w = np.asarray(weights, dtype=np.float64)[..., None]
    return np.concatenate([np.asarray(points, dtype=np.float64) * w, w], axis=-1)


def rational_derivatives(homog_derivs: np.ndarray) -> np.ndarray:
    """C^(k), k = 0..K, (K + 1, ..., 3) from the homogeneous derivatives (K + 1, ..., 4) by
    the quotient rule (Piegl & Tiller Eq. 4.8)."""
    a, w = homog_derivs[..., :3], homog_derivs[..., 3:]
    out = np.empty_like(a)
    for k in range(len(a)):
        acc = a[k].copy()
        for i in range(1, k + 1):
            acc -= math.comb(k, i) * w[i] * out[k - i]
        out[k] = acc / w[0]
    return out


def curvature_torsion(d1: np.ndarray, d2: np.ndarray, d3: np.ndarray) -> tuple[np.ndarray, ...]:
    """kappa = |C' x C''| / |C'|^3 and tau = (C' x C'') . C''' / |C' x C''|^2 (..., 3) -> (...);
    tau = 0 where kappa < KAPPA_STRAIGHT (the formula is 0/0 on a straight stretch)."""
    cross = np.cross(d1, d2)
    cross2 = np.einsum("...i,...i->...", cross, cross)
    speed = np.linalg.norm(d1, axis=-1)
    kappa = np.sqrt(cross2) / speed**3
    straight = kappa < KAPPA_STRAIGHT
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.einsum("...i,...i->...", cross, d3) / cross2
    return kappa, np.where(straight, 0.0, tau)


def evaluate_batch(basis: np.ndarray, points: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """(order + 1, B, m, 3) derivatives C^(k) of B curves sharing knots and parameters.

    ``basis``: (order + 1, m, n) from :func:`basis_matrices`; ``points`` (B, n, 3);
    ``weights`` (B, n).
    """
    homog = np.einsum("dmn,bnc->dbmc", basis, homogeneous(points, weights))
    return rational_derivatives(homog)


@dataclass(frozen=True)
class CurveSamples:
    """Samples of a curve at arc lengths ``s`` (mm): parameter, points, unit tangents,
    curvature and torsion (1/mm)."""

    s: np.ndarray
    u: np.ndarray
    xyz: np.ndarray
    tangent: np.ndarray
    kappa: np.ndarray
    tau: np.ndarray


@dataclass(frozen=True, eq=False)
class NurbsCurve:
    """A 3-D NURBS curve: control points (n, 3) mm, positive weights (n,), degree, knots."""

    control_points: np.ndarray
    weights: np.ndarray
    degree: int
    knots: np.ndarray

    def __post_init__(self) -> None:
        pts = np.asarray(self.control_points, dtype=np.float64)
        w = np.asarray(self.weights, dtype=np.float64)
        knots = np.asarray(self.knots, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 3 or w.shape != (len(pts),):
            raise InputError("must be (n, 3) points with n weights", field="control_points",
                             value=f"{pts.shape} / {w.shape}")  # fmt: skip
        if not (np.all(np.isfinite(pts)) and np.all(np.isfinite(w)) and np.all(w > 0)):
            raise InputError("must be finite with positive weights", field="control_points")
        if knots.shape != (len(pts) + self.degree + 1,) or np.any(np.diff(knots) < 0):
            raise InputError(f"must be {len(pts) + self.degree + 1} non-decreasing knots",
                             field="knots", value=knots.shape)  # fmt: skip
        object.__setattr__(self, "control_points", pts)
        object.__setattr__(self, "weights", w)
        object.__setattr__(self, "knots", knots)

    @classmethod
    def clamped(
        cls, control_points: np.ndarray, weights: np.ndarray | None, degree: int
    ) -> NurbsCurve:
        """A curve on :func:`clamped_uniform_knots` (weights default to 1)."""
        pts = np.asarray(control_points, dtype=np.float64)
        w = np.ones(len(pts)) if weights is None else weights
        return cls(pts, w, degree, clamped_uniform_knots(len(pts), degree))

    @property
    def domain(self) -> tuple[float, float]:
        p = self.degree
        return float(self.knots[p]), float(self.knots[-p - 1])

    @cached_property
    def _homog_spline(self) -> BSpline:
        return BSpline(self.knots, homogeneous(self.control_points, self.weights), self.degree)

    def derivatives(self, u: np.ndarray, order: int = 3) -> np.ndarray:
        """(order + 1, m, 3): C(u) and its first ``order`` derivatives at parameters u."""
        u = np.clip(np.asarray(u, dtype=np.float64).reshape(-1), *self.domain)
        spline = self._homog_spline
        homog = np.stack([spline(u, nu=d) if d <= self.degree else np.zeros((u.size, 4))
                          for d in range(order + 1)])  # fmt: skip
        return rational_derivatives(homog)

    def points(self, u: np.ndarray) -> np.ndarray:
        """(m, 3) curve points at parameters u."""
        return self.derivatives(u, order=0)[0]

    def curvature_torsion(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Analytic kappa and tau (1/mm) at parameters u."""
        d = self.derivatives(u, order=3)
        return curvature_torsion(d[1], d[2], d[3])

    def _speed(self, u: np.ndarray) -> np.ndarray:
        return np.linalg.norm(self.derivatives(u, order=1)[1], axis=-1)

    def _partial_length(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Gauss-Legendre arc length from a to b (element-wise), mm."""
        half, mid = 0.5 * (b - a), 0.5 * (b + a)
        u = mid[:, None] + half[:, None] * _GAUSS_X[None, :]
        return half * (self._speed(u.ravel()).reshape(u.shape) @ _GAUSS_W)

    @cached_property
    def _length_table(self) -> tuple[np.ndarray, np.ndarray]:
        """Parameter breakpoints (q,) and cumulative arc length at them (q,)."""
        p = self.degree
        spans = np.unique(self.knots[p : len(self.knots) - p])
        polygon = float(np.linalg.norm(np.diff(self.control_points, axis=0), axis=1).sum())
        per_span = max(4, math.ceil(polygon / _TABLE_STEP_MM / max(len(spans) - 1, 1)))
        u = np.concatenate([np.linspace(a, b, per_span, endpoint=False)
                            for a, b in itertools.pairwise(spans)]
                           + [spans[-1:]])  # fmt: skip
        cum = np.concatenate([[0.0], np.cumsum(self._partial_length(u[:-1], u[1:]))])
        return u, cum

    @property
    def length(self) -> float:
        """Arc length, mm (Gauss-Legendre on short sub-intervals: exact to rounding)."""
        return float(self._length_table[1][-1])

    def parameters_at(self, s: np.ndarray) -> np.ndarray:
        """Parameters u where the arc length from the start equals s (Newton on a table)."""
        table_u, table_s = self._length_table
        s = np.clip(np.asarray(s, dtype=np.float64).reshape(-1), 0.0, table_s[-1])
        i = np.clip(np.searchsorted(table_s, s, side="right") - 1, 0, len(table_u) - 2)
        a, b = table_u[i], table_u[i + 1]
        frac = (s - table_s[i]) / np.maximum(table_s[i + 1] - table_s[i], 1e-300)
        u = a + frac * (b - a)
        for _ in range(_NEWTON_ITERATIONS):
            err = table_s[i] + self._partial_length(a, u) - s
            u = np.clip(u - err / self._speed(u), a, b)
        return u

    def sample(self, spacing: float = 1.0) -> CurveSamples:
        """Samples at arc lengths 0, spacing, 2 spacing, ..., plus the end (as
        ``PipePath.resample``), with analytic kappa and tau."""
        if not spacing > 0:
            raise InputError("must be > 0", field="spacing", value=spacing)
        length = self.length
        s = np.arange(math.ceil(length / spacing * (1.0 - 1e-12))) * spacing
        s = np.append(s, length)
        u = self.parameters_at(s)
        d = self.derivatives(u, order=3)
        kappa, tau = curvature_torsion(d[1], d[2], d[3])
        tangent = d[1] / np.linalg.norm(d[1], axis=-1, keepdims=True)
        return CurveSamples(s=s, u=u, xyz=d[0], tangent=tangent, kappa=kappa, tau=tau)

    def to_dict(self) -> dict:
        """JSON-ready description (mm)."""
        return {"units": "mm", "degree": self.degree, "knots": self.knots.tolist(),
                "control_points": self.control_points.tolist(),
                "weights": self.weights.tolist()}  # fmt: skip
