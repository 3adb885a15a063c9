"""Piecewise cubic Hermite profiles with zero node derivatives (Eq. 17-18, Section 3.2).

On each interval ``[s_t, s_{t+1}]`` of length ``L`` the profile is the cubic of Eq. (17)
with the conditions of Eq. (18) and ``kappa'_t = 0`` (Section 3.2):
``H(s) = v_t + (v_{t+1} - v_t) h(u)``, ``u = (s - s_t) / L``, ``h(u) = u^2 (3 - 2u)``,
evaluated from the nearer node (:func:`lerp`) so node values and constant pieces are exact.
Value and first derivative are continuous at every node (the derivative is zero there).
Outside ``[s_0, s_T]`` the profile is continued by its end values, which keeps it C1.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def hermite_basis(u: ArrayLike) -> NDArray[np.float64]:
    """h(u) = u^2 (3 - 2u): h(0) = 0, h(1) = 1, h'(0) = h'(1) = 0 (Eq. 18, zero slopes)."""
    u = np.asarray(u, dtype=np.float64)
    return u * u * (3.0 - 2.0 * u)


def hermite_basis_derivative(u: ArrayLike) -> NDArray[np.float64]:
    """dh/du = 6u (1 - u)."""
    u = np.asarray(u, dtype=np.float64)
    return 6.0 * u * (1.0 - u)


def lerp(a: ArrayLike, b: ArrayLike, h: ArrayLike) -> NDArray[np.float64]:
    """a + (b - a) h, exact at h = 0 and h = 1 and constant when a == b."""
    a, b, h = (np.asarray(x, dtype=np.float64) for x in (a, b, h))
    d = b - a
    return np.where(h < 0.5, a + d * h, b - d * (1.0 - h))


def check_nodes(s_nodes: ArrayLike) -> NDArray[np.float64]:
    """Return ``s_nodes`` as float64 after checking: 1-D, >= 2 finite, strictly increasing."""
    s_nodes = np.asarray(s_nodes, dtype=np.float64)
    if s_nodes.ndim != 1 or s_nodes.size < 2:
        raise ValueError(f"s_nodes must be 1-D with at least 2 nodes, got shape {s_nodes.shape}")
    if not np.all(np.isfinite(s_nodes)):
        raise ValueError("s_nodes must be finite")
    if not np.all(np.diff(s_nodes) > 0.0):
        raise ValueError("s_nodes must be strictly increasing")
    return s_nodes


def _locate(
    s_nodes: NDArray[np.float64], values: ArrayLike, s: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Interval data at ``s``: (left values, right values, u in [0, 1], interval lengths)."""
    values = np.asarray(values, dtype=np.float64)
    if values.shape[:1] != s_nodes.shape:
        raise ValueError(f"values must have {s_nodes.size} rows, got shape {values.shape}")
    s = np.asarray(s, dtype=np.float64)
    idx = np.clip(np.searchsorted(s_nodes, s, side="right") - 1, 0, s_nodes.size - 2)
    length = s_nodes[idx + 1] - s_nodes[idx]
    u = np.clip((s - s_nodes[idx]) / length, 0.0, 1.0)
    trailing = (1,) * (values.ndim - 1)
    u = u.reshape(u.shape + trailing)
    length = length.reshape(length.shape + trailing)
    return values[idx], values[idx + 1], u, length


def hermite_eval(s_nodes: ArrayLike, values: ArrayLike, s: ArrayLike) -> NDArray[np.float64]:
    """Profile value at ``s`` (any shape) for node values ``values`` of shape (n, ...), Eq. (17).

    The result has shape ``s.shape + values.shape[1:]``.
    """
    nodes = check_nodes(s_nodes)
    left, right, u, _ = _locate(nodes, values, s)
    return lerp(left, right, hermite_basis(u))


def hermite_derivative(s_nodes: ArrayLike, values: ArrayLike, s: ArrayLike) -> NDArray[np.float64]:
    """Profile derivative d/ds at ``s`` (zero at every node and beyond the ends), Eq. (18)."""
    nodes = check_nodes(s_nodes)
    left, right, u, length = _locate(nodes, values, s)
    return (right - left) * hermite_basis_derivative(u) / length


def crossing_tau(kappa0: ArrayLike, tau0: ArrayLike, kappa1: ArrayLike,
                 tau1: ArrayLike) -> NDArray[np.float64]:  # fmt: skip
    """τ where a zero-slope segment's κ changes sign; 0 where κ keeps its sign.

    κ and τ share the Hermite weight h(u) (Eq. 17-18), so κ is 0 at h* = κ0/(κ0 − κ1) and
    τ there is τ0 + h*(τ1 − τ0). A reversed bend (κ of either sign) keeps Eq. (11) only
    if this is 0: κ = 0 with τ ≠ 0 has R0 = 0 (docs/equations.md, Eq. 7).
    """
    k0, k1 = np.asarray(kappa0, np.float64), np.asarray(kappa1, np.float64)
    t0, t1 = np.asarray(tau0, np.float64), np.asarray(tau1, np.float64)
    flips = k0 * k1 < 0.0
    h = np.where(flips, k0 / np.where(flips, k0 - k1, 1.0), 0.0)
    return np.where(flips, t0 + h * (t1 - t0), 0.0)
