"""Polyline helpers for axis comparison: arc length, resampling, exact closest points.

All arrays are float64 in millimetres; a polyline is an ``(n, 3)`` array of vertices.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.spatial import cKDTree

#: Nearest vertices examined per query point; the exact foot point is searched on the
#: segments adjacent to them (enough for a polyline sampled finer than the distances).
_CANDIDATE_VERTICES = 8


def arc_length(xyz: np.ndarray) -> np.ndarray:
    """Cumulative arc length ``(n,)`` of a polyline ``(n, 3)``, starting at 0."""
    seg = np.linalg.norm(np.diff(xyz, axis=0), axis=1)
    return np.concatenate(([0.0], np.cumsum(seg)))


def interpolate(s: np.ndarray, xyz: np.ndarray, s_new: np.ndarray) -> np.ndarray:
    """Points of the polyline ``xyz`` (arc length ``s``) at arc lengths ``s_new``, linearly."""
    return np.stack([np.interp(s_new, s, xyz[:, k]) for k in range(xyz.shape[1])], axis=1)


def resample(xyz: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Resample by arc length: both end points kept, equal steps of at most ``spacing`` mm.

    Returns ``(s, points)``: the step is ``L / ceil(L / spacing)``.
    """
    s = arc_length(xyz)
    n = max(int(np.ceil(s[-1] / spacing - 1e-9)), 1) + 1
    s_new = np.linspace(0.0, s[-1], n)
    return s_new, interpolate(s, xyz, s_new)


@dataclass(frozen=True)
class ClosestPoints:
    """Foot points of query points on a polyline."""

    distance: np.ndarray  #: (m,) minimum Euclidean distance, mm
    s: np.ndarray  #: (m,) arc length of the foot point along the polyline, mm
    point: np.ndarray  #: (m, 3) foot point


class Polyline:
    """A polyline with a k-d tree on its vertices for exact point-to-curve distances.

    The exact minimum is taken over the segments adjacent to the nearest vertices, so the
    polyline should be sampled finer than the distances of interest (e.g. 0.5-1 mm).
    """

    def __init__(self, xyz: np.ndarray) -> None:
        self.xyz = np.ascontiguousarray(xyz, dtype=np.float64)
        if self.xyz.ndim != 2 or self.xyz.shape[0] < 2:
            raise ValueError("a polyline needs at least two vertices")
        self.s = arc_length(self.xyz)
        self._tree = cKDTree(self.xyz)

    @property
    def length(self) -> float:
        return float(self.s[-1])

    def closest(self, points: np.ndarray) -> ClosestPoints:
        """Minimum distance from each point ``(m, 3)`` to the polyline, with its foot point."""
        points = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
        k = min(_CANDIDATE_VERTICES, len(self.xyz))
        _, idx = self._tree.query(points, k=k)
        dist, s_foot, foot = _project(points, self.xyz, self.s, idx.reshape(len(points), k))
        return ClosestPoints(dist, s_foot, foot)


@njit(cache=True)
def _project(
    points: np.ndarray, xyz: np.ndarray, s: np.ndarray, idx: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact foot points on the segments adjacent to candidate vertices ``idx (m, k)``.

    Hand-written in numba: the vectorised numpy version builds (m, 2k, 3) temporaries and
    was about 10x slower on a 300k-point cloud.
    """
    m, k = idx.shape
    n = xyz.shape[0]
    dist = np.empty(m)
    s_foot = np.empty(m)
    foot = np.empty((m, 3))
    for p in range(m):
        best = np.inf
        for c in range(k):
            for start in (idx[p, c] - 1, idx[p, c]):
                if start < 0 or start > n - 2:
                    continue
                dd = 0.0
                dp = 0.0
                for a in range(3):
                    seg = xyz[start + 1, a] - xyz[start, a]
                    dd += seg * seg
                    dp += (points[p, a] - xyz[start, a]) * seg
                t = min(max(dp / dd, 0.0), 1.0) if dd > 0 else 0.0
                d2 = 0.0
                for a in range(3):
                    diff = points[p, a] - (xyz[start, a] + t * (xyz[start + 1, a] - xyz[start, a]))
                    d2 += diff * diff
                if d2 < best:
                    best = d2
                    s_foot[p] = s[start] + t * (s[start + 1] - s[start])
                    for a in range(3):
                        foot[p, a] = xyz[start, a] + t * (xyz[start + 1, a] - xyz[start, a])
        dist[p] = np.sqrt(best)
    return dist, s_foot, foot
