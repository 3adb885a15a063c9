"""Chatter check of a die program: axis reversals in bursts and single-sample snaps.

The die poses of Eq. (9) are functions of the pusher travel z, so chatter is a property of
the geometry, not of the feed: slowing the feed keeps every axis within its speed and
acceleration limits (``fpro.manufacturing.feed``) but a die that swings back and forth
every few millimetres of tube, or jumps in one sample, still marks the pipe. Two rules,
per axis X, Y (mm) and A, B (deg), thresholds in :class:`~fpro.manufacturing.params.ChatterLimits`
(docs/manufacturing.md, "Chatter"):

* **reversal burst**: a reversal is a turning point of the axis position q(z) whose swing
  (the move from one confirmed turning point to the next) is at least ``reversal_mm`` /
  ``reversal_deg`` (a hysteresis, so rounding wiggles never count). More than
  ``max_reversals`` of them within any ``window_mm`` of pusher travel (default the die's
  transition length k·A0, the tube length one die pose shapes) is a burst.
* **snap**: one sample step moves the axis by at least ``snap_mm`` / ``snap_deg`` at a
  rate |Δq/Δz| at least ``snap_ratio`` times the rate of each neighbouring step: the move
  happens in one sample instead of along a ramp.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from fpro.manufacturing.freebend import FloatArray
from fpro.manufacturing.params import ChatterLimits

#: The axes checked, in the order of the program files; the feed Z never reverses.
AXES = ("x", "y", "a", "b")
#: Axis -> unit in reports, factor from the inside unit (mm, rad) to it.
_UNITS = {"x": ("mm", 1.0), "y": ("mm", 1.0), "a": ("deg", math.degrees(1.0)),
          "b": ("deg", math.degrees(1.0))}  # fmt: skip


@dataclass(frozen=True)
class ChatterEvent:
    """One reversal burst or snap of one axis, samples ``first..last``."""

    kind: str  #: "reversals" or "snap"
    axis: str
    first: int
    last: int
    count: int  #: reversals in the burst (1 for a snap)
    amplitude: float  #: largest swing (burst) or the step (snap), file units
    s_start_mm: float
    s_end_mm: float
    t_start_s: float
    t_end_s: float

    def to_json(self) -> dict[str, Any]:
        unit = _UNITS[self.axis][0]
        return {"kind": self.kind, "axis": self.axis.upper(), "first_index": self.first,
                "last_index": self.last, "count": self.count,
                f"amplitude_{unit}": self.amplitude, "s_start_mm": self.s_start_mm,
                "s_end_mm": self.s_end_mm, "t_start_s": self.t_start_s,
                "t_end_s": self.t_end_s}  # fmt: skip

    def __str__(self) -> str:
        unit = _UNITS[self.axis][0]
        where = (f"s = {self.s_start_mm:.1f}..{self.s_end_mm:.1f} mm, "
                 f"t = {self.t_start_s:.1f}..{self.t_end_s:.1f} s")  # fmt: skip
        if self.kind == "snap":
            return f"chatter: axis {self.axis.upper()} snaps {self.amplitude:.3g} {unit} in one " \
                f"sample at {where}"
        return (f"chatter: axis {self.axis.upper()} reverses {self.count} times (swings up to "
                f"{self.amplitude:.3g} {unit}) at {where}")


@dataclass(frozen=True)
class ChatterReport:
    """The events of one program and the thresholds they were found with."""

    limits: ChatterLimits
    window_mm: float  #: the window used (``limits.window_mm`` or k·A0)
    events: tuple[ChatterEvent, ...]
    reversals: dict[str, int]  #: axis -> every counted reversal, bursts or not

    @property
    def ok(self) -> bool:
        return not self.events

    def to_json(self) -> dict[str, Any]:
        return {"ok": self.ok, "limits": self.limits.model_dump(), "window_mm": self.window_mm,
                "reversals": {a.upper(): n for a, n in self.reversals.items()},
                "events": [e.to_json() for e in self.events]}  # fmt: skip


def turning_points(q: FloatArray, amplitude: float) -> tuple[np.ndarray, FloatArray]:
    """Indices of the confirmed turning points of ``q`` with hysteresis ``amplitude``, and
    the swing into each (its distance from the previous turning point or the start, ≥
    ``amplitude``). The direction is set once q leaves its start by ``amplitude``; an
    extreme is confirmed once q has come back from it by ``amplitude``."""
    idx: list[int] = []
    swing: list[float] = []
    anchor, direction, ext = float(q[0]), 0, 0
    for i in range(1, q.size):
        if direction == 0:
            if abs(q[i] - anchor) >= amplitude:
                direction, ext = (1 if q[i] > anchor else -1), i
        elif direction * (q[i] - q[ext]) > 0.0:
            ext = i
        elif direction * (q[ext] - q[i]) >= amplitude:
            idx.append(ext)
            swing.append(abs(float(q[ext]) - anchor))
            anchor, direction, ext = float(q[ext]), -direction, i
    return np.asarray(idx, dtype=np.int64), np.asarray(swing, dtype=np.float64)


def _bursts(z: FloatArray, rev: np.ndarray, window: float,
            most: int) -> list[tuple[int, int]]:  # fmt: skip
    """(first, last) positions in ``rev`` of the runs of reversals that put more than
    ``most`` into one ``window`` (mm) of pusher travel."""
    zr = z[rev]
    end = np.searchsorted(zr, zr + window, side="right")  # window [z_j, z_j + W]
    hot = np.zeros(zr.size + 1, dtype=np.int64)
    for j in np.flatnonzero(end - np.arange(zr.size) > most):
        hot[j] += 1
        hot[end[j]] -= 1
    covered = np.cumsum(hot)[:-1] > 0
    edges = np.diff(np.concatenate(([0], covered.astype(np.int8), [0])))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1, strict=True))


def _snaps(z: FloatArray, q: FloatArray, threshold: float, ratio: float) -> np.ndarray:
    """Sample indices i ≥ 1 whose step from i − 1 is a snap (module docstring)."""
    step = np.diff(q)
    rate = np.abs(step) / np.diff(z)
    before = np.concatenate(([0.0], rate[:-1]))
    after = np.concatenate((rate[1:], [0.0]))
    snap = (np.abs(step) >= threshold) & (rate >= ratio * np.maximum(before, after))
    return np.flatnonzero(snap) + 1


def chatter(z: FloatArray, s: FloatArray, t: FloatArray, positions: dict[str, FloatArray],
            limits: ChatterLimits | None = None, *,
            transition_mm: float = 60.0) -> ChatterReport:  # fmt: skip
    """Reversal bursts and snaps of the axes X, Y, A, B (module docstring).

    ``z``, ``s``, ``t``: pusher travel, arc length and time of the n samples; ``positions``:
    axis -> (n,) position in mm or rad (as :func:`fpro.manufacturing.program` keys them);
    ``transition_mm``: the die's transition length k·A0, the window when
    ``limits.window_mm`` is None.
    """
    limits = limits or ChatterLimits()
    window = transition_mm if limits.window_mm is None else limits.window_mm
    events: list[ChatterEvent] = []
    counts: dict[str, int] = {}
    for axis in AXES:
        q = np.asarray(positions[axis], dtype=np.float64)
        factor = _UNITS[axis][1]
        rev, _ = turning_points(q, limits.amplitude(axis))
        counts[axis] = int(rev.size)
        for a, b in _bursts(z, rev, window, limits.max_reversals):
            i, j = int(rev[a]), int(rev[b])
            inner = np.abs(np.diff(q[rev[a : b + 1]]))  # swings between the burst's turns
            events.append(ChatterEvent("reversals", axis, i, j, int(b - a + 1),
                                       float(factor * inner.max()), float(s[i]),
                                       float(s[j]), float(t[i]), float(t[j])))  # fmt: skip
        for i in _snaps(z, q, limits.snap(axis), limits.snap_ratio):
            events.append(ChatterEvent("snap", axis, int(i - 1), int(i), 1,
                                       float(factor * abs(q[i] - q[i - 1])), float(s[i - 1]),
                                       float(s[i]), float(t[i - 1]), float(t[i])))  # fmt: skip
    events.sort(key=lambda e: (e.first, AXES.index(e.axis)))
    return ChatterReport(limits=limits, window_mm=float(window), events=tuple(events),
                         reversals=counts)
