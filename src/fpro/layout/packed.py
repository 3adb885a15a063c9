"""The delivered tubes packed for fast distance queries (a numba kernel).

The closure and the shortening query the composite field thousands of times with a few
dozen points each; looping over per-tube trees in Python cost 2.9 ms per call of 64 points
with seven aeroengine tubes (docs/layout.md). Here every tube's 1 mm polyline is packed
into one array, cut into blocks of :data:`BLOCK_SEGMENTS` segments with a bounding sphere
each, and one compiled loop measures the exact point-to-segment distance only inside the
blocks that can beat the best distance found so far. Hand-written because no library
offers a batched, bounded, offset point-to-polyline distance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np
from numpy.typing import NDArray

#: Segments per bounding sphere.
BLOCK_SEGMENTS = 16

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


@dataclass(frozen=True)
class PackedTubes:
    """Tube axes packed into blocks; ``offsets[t]`` is subtracted from tube t's distance."""

    vertices: FloatArray  #: (V, 3) every tube's polyline, one after another
    block_first: IntArray  #: (B,) first segment (its start vertex) of each block
    block_end: IntArray  #: (B,) one past the last segment's start vertex
    centres: FloatArray  #: (B, 3) bounding-sphere centres
    radii: FloatArray  #: (B,) bounding-sphere radii
    tube_blocks: IntArray  #: (T + 1,) block ranges of the tubes
    offsets: FloatArray  #: (T,)

    @classmethod
    def pack(cls, axes: list[FloatArray], offsets: list[float]) -> PackedTubes:
        """Pack polylines (K_t >= 2, 3) with their offsets."""
        vertices, first, end, centres, radii, tube_blocks = [], [], [], [], [], [0]
        base = 0
        for axis in axes:
            axis = np.asarray(axis, dtype=np.float64)
            n_seg = len(axis) - 1
            for lo in range(0, n_seg, BLOCK_SEGMENTS):
                hi = min(lo + BLOCK_SEGMENTS, n_seg)
                pts = axis[lo:hi + 1]
                centre = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
                first.append(base + lo)
                end.append(base + hi)
                centres.append(centre)
                radii.append(float(np.linalg.norm(pts - centre, axis=1).max()))
            vertices.append(axis)
            base += len(axis)
            tube_blocks.append(len(first))
        return cls(
            vertices=np.ascontiguousarray(np.concatenate(vertices) if vertices
                                          else np.zeros((0, 3))),
            block_first=np.asarray(first, dtype=np.int64),
            block_end=np.asarray(end, dtype=np.int64),
            centres=np.asarray(centres, dtype=np.float64).reshape(-1, 3),
            radii=np.asarray(radii, dtype=np.float64),
            tube_blocks=np.asarray(tube_blocks, dtype=np.int64),
            offsets=np.asarray(offsets, dtype=np.float64),
        )  # fmt: skip

    def distance(self, points: FloatArray, upper: FloatArray) -> FloatArray:
        """min_t (|p - axis_t| - offset_t) (M,) for points (M, 3), exact wherever it is below
        ``upper`` (M,); ``upper`` elsewhere."""
        pts = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
        bound = np.ascontiguousarray(np.broadcast_to(upper, (len(pts),)), dtype=np.float64)
        return _tube_distance(pts, bound, self.vertices, self.block_first, self.block_end,
                              self.centres, self.radii, self.tube_blocks, self.offsets)


@nb.njit(cache=True)
def _tube_distance(points, upper, vertices, block_first, block_end, centres, radii,
                   tube_blocks, offsets):  # pragma: no cover - compiled
    out = np.empty(points.shape[0])
    for p in range(points.shape[0]):
        px, py, pz = points[p, 0], points[p, 1], points[p, 2]
        best = upper[p]
        for t in range(offsets.shape[0]):
            off = offsets[t]
            for b in range(tube_blocks[t], tube_blocks[t + 1]):
                cx, cy, cz = px - centres[b, 0], py - centres[b, 1], pz - centres[b, 2]
                if np.sqrt(cx * cx + cy * cy + cz * cz) - radii[b] - off >= best:
                    continue
                for i in range(block_first[b], block_end[b]):
                    ax, ay, az = vertices[i, 0], vertices[i, 1], vertices[i, 2]
                    ux = vertices[i + 1, 0] - ax
                    uy = vertices[i + 1, 1] - ay
                    uz = vertices[i + 1, 2] - az
                    wx, wy, wz = px - ax, py - ay, pz - az
                    ll = ux * ux + uy * uy + uz * uz
                    s = (wx * ux + wy * uy + wz * uz) / ll if ll > 0.0 else 0.0
                    s = min(max(s, 0.0), 1.0)
                    dx, dy, dz = wx - s * ux, wy - s * uy, wz - s * uz
                    d = np.sqrt(dx * dx + dy * dy + dz * dz) - off
                    if d < best:
                        best = d
        out[p] = best
    return out
