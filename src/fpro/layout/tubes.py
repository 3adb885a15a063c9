"""Delivered pipes as obstacles: their centre lines, exact distances to them (docs/layout.md).

A delivered tube is its centre line sampled every :data:`SAMPLE_SPACING_MM` (a polyline
whose chords lie within h²/(8 R_min) = 0.00125 mm of the arcs at R_min = 100 mm) and its
radius. The distance of a point to a tube's axis is the exact point-to-segment distance
to that polyline: a ``scipy.spatial.cKDTree`` over the vertices finds the nearest ones and
the segments on either side of them are measured. Adding or removing a tube touches only
that tube's tree: nothing is rebuilt.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

#: Centre-line sample spacing of a delivered tube, mm (at most 1 mm: docs/layout.md).
SAMPLE_SPACING_MM = 1.0
#: Nearest vertices whose adjacent segments are measured per query point. A point at
#: distance d from the polyline is measured within h²/(8 d) (h: the spacing) even when its
#: nearest segment is next to none of them: 0.004 mm at d = 30 mm, h = 1 mm.
NEAREST_VERTICES = 3


def segment_distance(points: NDArray[np.float64], a: NDArray[np.float64],
                     b: NDArray[np.float64]) -> NDArray[np.float64]:  # fmt: skip
    """Distance (M,) of points (M, 3) to the segments a[i]-b[i] (M, 3), exact."""
    ab = b - a
    length2 = np.einsum("ij,ij->i", ab, ab)
    t = np.einsum("ij,ij->i", points - a, ab) / np.where(length2 > 0, length2, 1.0)
    closest = a + np.clip(t, 0.0, 1.0)[:, None] * ab
    return np.linalg.norm(points - closest, axis=1)


@dataclass(eq=False)
class Tube:
    """One delivered tube: its centre-line polyline (K, 3) and radius (diameter / 2), mm."""

    name: str
    axis: NDArray[np.float64]
    radius: float
    tree: cKDTree = field(init=False, repr=False)
    #: the longest segment, mm
    step: float = field(init=False)
    #: (2, 3) bounding box of the axis
    box: NDArray[np.float64] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.axis = np.ascontiguousarray(self.axis, dtype=np.float64)
        if self.axis.ndim != 2 or self.axis.shape[1] != 3 or len(self.axis) < 2:
            raise ValueError(f"a tube axis is a polyline (K >= 2, 3), got {self.axis.shape}")
        self.tree = cKDTree(self.axis)
        self.step = float(np.linalg.norm(np.diff(self.axis, axis=0), axis=1).max())
        self.box = np.stack([self.axis.min(axis=0), self.axis.max(axis=0)])

    @classmethod
    def from_path(cls, name: str, path: object, spacing: float = SAMPLE_SPACING_MM) -> Tube:
        """The tube of a ``PipePath`` (its diameter), sampled every ``spacing`` mm."""
        return cls(name, path.sample(spacing).xyz, 0.5 * float(path.diameter))  # type: ignore[attr-defined]

    def axis_distance(self, points: NDArray[np.float64],
                      upper: float | NDArray[np.float64] = np.inf
                      ) -> NDArray[np.float64]:  # fmt: skip
        """Exact distance (M,) of points (M, 3) to the axis polyline; a point whose nearest
        vertex lies beyond ``upper`` (scalar or (M,)) + :attr:`step` gets ``inf``."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        out = np.full(len(pts), np.inf)
        if not len(pts):
            return out
        k = min(NEAREST_VERTICES, len(self.axis))
        bound = np.broadcast_to(np.asarray(upper, dtype=np.float64), (len(pts),)) + self.step
        # only points within ``bound`` of the axis's bounding box can be near a vertex
        gap = np.maximum(self.box[0] - pts, 0.0) + np.maximum(pts - self.box[1], 0.0)
        rows = np.nonzero(np.einsum("ij,ij->i", gap, gap) <= bound**2)[0]
        if not len(rows):
            return out
        dist, idx = self.tree.query(pts[rows], k=k, distance_upper_bound=float(bound[rows].max()))
        dist, idx = dist.reshape(len(rows), k), idx.reshape(len(rows), k)
        hit = dist[:, 0] <= bound[rows]
        rows, idx = rows[hit], idx[hit]
        if not len(rows):
            return out
        last = len(self.axis) - 1
        best = np.full(len(rows), np.inf)
        for j in range(k):
            i = idx[:, j]
            valid = i <= last  # a missing neighbour has index len(axis)
            i = np.where(valid, i, 0)
            for lo in (np.maximum(i - 1, 0), np.minimum(i, last - 1)):
                d = segment_distance(pts[rows], self.axis[lo], self.axis[lo + 1])
                best = np.minimum(best, np.where(valid, d, np.inf))
        out[rows] = best
        return out


class TubeSet:
    """The delivered tubes, added and removed one at a time (incremental: per-tube trees)."""

    def __init__(self) -> None:
        self._tubes: dict[str, Tube] = {}
        #: counts every change, so views can tell when their packed copy is stale
        self.version = 0

    def add(self, tube: Tube) -> None:
        """Add ``tube`` (a name already held is replaced)."""
        self._tubes[tube.name] = tube
        self.version += 1

    def remove(self, name: str) -> Tube:
        """Remove and return the tube ``name`` (rip-up)."""
        self.version += 1
        return self._tubes.pop(name)

    def __contains__(self, name: object) -> bool:
        return name in self._tubes

    def __iter__(self):  # type: ignore[no-untyped-def]
        return iter(list(self._tubes.values()))

    def __len__(self) -> int:
        return len(self._tubes)

    @property
    def names(self) -> list[str]:
        return list(self._tubes)

    def get(self, name: str) -> Tube:
        return self._tubes[name]
