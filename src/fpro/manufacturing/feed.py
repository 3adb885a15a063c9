"""Feed scheduling: slow the pusher where an axis would exceed its speed or acceleration.

The die poses are fixed by the geometry (Eq. 7-9) as functions of the pusher travel z;
only the timing is free. With feed speed v(z) = dz/dt an axis q moves at q' v and
accelerates at q'' v² + q' v v' (primes: d/dz). The schedule takes, per sample, the
largest v ≤ v_z with |q'| v ≤ v_max and |q''| v² ≤ a_max for every axis, then limits the
feed's own acceleration by a forward and a backward pass (v_{i+1}² ≤ v_i² + 2 a_z Δz, the
look-ahead of CNC feed planning), and repeats with the limits scaled down where the
measured kinematics, which include the q' v v' term, still exceed them. Eq. (10) is the
special case v ≡ v_z. The program gets longer, never infeasible.
"""

from __future__ import annotations

import numpy as np

from fpro.manufacturing.freebend import FloatArray
from fpro.manufacturing.params import AxisLimits

#: Rounds of the schedule (each scales the per-sample limits down where the measured
#: kinematics still exceed them), the share of each limit it aims at, and the slack
#: allowed on a limit when a program is checked.
ROUNDS = 20
TARGET = 0.99
SLACK = 1e-3


def kinematics(t: FloatArray, q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Velocity and acceleration of an axis sampled at non-uniform times ``t``: second
    order differences inside and at the ends (first order for two samples)."""
    order = 2 if t.size >= 3 else 1
    v = np.gradient(q, t, edge_order=order)
    return v, np.gradient(v, t, edge_order=order)


def times(z: FloatArray, speed: FloatArray) -> FloatArray:
    """Time stamps of samples at pusher travel ``z`` fed at ``speed`` (mm/s): the first
    at z[0] / speed[0] (Eq. 10's lead-in), then the trapezoid rule on dt = dz / v."""
    dt = 2.0 * np.diff(z) / (speed[1:] + speed[:-1])
    return np.concatenate([[z[0] / speed[0]], z[0] / speed[0] + np.cumsum(dt)])


def _look_ahead(z: FloatArray, cap: FloatArray, accel: float) -> FloatArray:
    """The largest speed profile under ``cap`` with |d(v²)/dz| ≤ 2 ``accel``."""
    v = cap.copy()
    dz = np.diff(z)
    for i in range(1, v.size):  # forward: how fast it can have become
        v[i] = min(v[i], np.sqrt(v[i - 1] ** 2 + 2.0 * accel * dz[i - 1]))
    for i in range(v.size - 2, -1, -1):  # backward: how slow it must get in time
        v[i] = min(v[i], np.sqrt(v[i + 1] ** 2 + 2.0 * accel * dz[i]))
    return v


def feed_schedule(z: FloatArray, positions: dict[str, FloatArray], v_z: float,
                  limits: AxisLimits) -> FloatArray:  # fmt: skip
    """Feed speed (n,) at every sample (module docstring); ``positions`` are the axes
    other than the feed, keyed as :meth:`AxisLimits.of`."""
    order = 2 if z.size >= 3 else 1
    cap = np.full(z.size, float(v_z))
    for axis, q in positions.items():  # the limits of each axis alone, at constant feed
        d1 = np.gradient(q, z, edge_order=order)
        d2 = np.gradient(d1, z, edge_order=order)
        v_max, a_max = limits.of(axis)
        with np.errstate(divide="ignore"):
            cap = np.minimum(cap, v_max / np.abs(d1))
            cap = np.minimum(cap, np.sqrt(a_max / np.abs(d2)))
    factor = np.ones(z.size)  # per-sample scaling of the cap, lowered where still over
    speed = cap
    for _ in range(ROUNDS):
        speed = _look_ahead(z, cap * factor, limits.feed_acceleration_mm_s2)
        ratio = excess(times(z, speed), positions, limits)
        if ratio.max() <= TARGET:
            break
        over = ratio > TARGET
        factor[over] *= TARGET / ratio[over]
    return speed


def excess(t: FloatArray, positions: dict[str, FloatArray], limits: AxisLimits) -> FloatArray:
    """Per sample, the largest ratio of an axis's |velocity| to its limit or of the square
    root of its |acceleration| to the square root of its limit (≤ 1: within limits)."""
    ratio = np.zeros(t.size)
    for axis, q in positions.items():
        v, a = kinematics(t, q)
        v_max, a_max = limits.of(axis)
        ratio = np.maximum(ratio, np.maximum(np.abs(v) / v_max, np.sqrt(np.abs(a) / a_max)))
    return ratio
