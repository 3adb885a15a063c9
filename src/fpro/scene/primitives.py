"""Exact signed distances of the analytic obstacles (negative inside), numba-compiled.

Every primitive is packed into flat arrays (a :class:`PrimitiveTable`) so one compiled kernel
evaluates the union (minimum) of all of them at many points, or directly on the nodes of the
field grid without materialising the node coordinates. Cylinders, cones and revolved
profiles share one kernel: the distance to a solid of revolution is the 2D distance, in the
meridian half-plane (rho, z), to its profile polygon. Hand-written because no maintained
library offers batched, compiled SDFs of these shapes; each formula is checked against an
independent reference in ``tests/scene/test_primitives.py``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numba as nb
import numpy as np

from fpro.scene.model import (
    BoxObstacle,
    CapsuleObstacle,
    ConeObstacle,
    CylinderObstacle,
    RevolveObstacle,
    SphereObstacle,
    TorusObstacle,
)

BOX, SPHERE, PROFILE, TORUS, CAPSULE = 0, 1, 2, 3, 4

AnalyticObstacle = (
    BoxObstacle
    | SphereObstacle
    | CylinderObstacle
    | ConeObstacle
    | TorusObstacle
    | CapsuleObstacle
    | RevolveObstacle
)


@dataclass(frozen=True)
class PrimitiveTable:
    """Packed primitives: obstacle i has kind[i], centre[i], rotation[i] (local to world),
    parameters params[start[i]:start[i] + count[i]], clearance[i] and a bounding radius."""

    kind: np.ndarray  # (P,) int64
    centre: np.ndarray  # (P, 3)
    rotation: np.ndarray  # (P, 3, 3)
    start: np.ndarray  # (P,) int64
    count: np.ndarray  # (P,) int64
    params: np.ndarray  # (Q,)
    clearance: np.ndarray  # (P,)
    radius: np.ndarray  # (P,) bounding radius about centre

    def __len__(self) -> int:
        return len(self.kind)


def _params(ob: AnalyticObstacle) -> tuple[int, list[float]]:
    """Kind code and parameter list of one obstacle (profiles as flat [z0, r0, z1, r1, ...])."""
    if isinstance(ob, BoxObstacle):
        return BOX, [s / 2 for s in ob.size]
    if isinstance(ob, SphereObstacle):
        return SPHERE, [ob.radius]
    if isinstance(ob, TorusObstacle):
        return TORUS, [ob.major_radius, ob.minor_radius]
    if isinstance(ob, CapsuleObstacle):
        return CAPSULE, [ob.radius, ob.length / 2]
    if isinstance(ob, CylinderObstacle):
        h = ob.length / 2
        return PROFILE, [-h, ob.radius, h, ob.radius]
    if isinstance(ob, ConeObstacle):
        h = ob.length / 2
        return PROFILE, [-h, ob.radius_start, h, ob.radius_end]
    if isinstance(ob, RevolveObstacle):
        return PROFILE, [c for zr in ob.profile for c in zr]
    raise TypeError(f"not an analytic obstacle: {type(ob).__name__}")


def _bounding_radius(kind: int, p: list[float]) -> float:
    if kind == BOX:
        return float(np.linalg.norm(p))
    if kind == SPHERE:
        return p[0]
    if kind == TORUS:
        return p[0] + p[1]
    if kind == CAPSULE:
        return p[0] + p[1]
    zr = np.reshape(p, (-1, 2))
    return float(np.max(np.hypot(zr[:, 0], zr[:, 1])))


def pack_primitives(obstacles: Sequence[AnalyticObstacle]) -> PrimitiveTable:
    """Pack analytic obstacles for the compiled kernels."""
    kinds, starts, counts, params, radii = [], [], [], [], []
    for ob in obstacles:
        kind, p = _params(ob)
        kinds.append(kind)
        starts.append(len(params))
        counts.append(len(p))
        params.extend(p)
        radii.append(_bounding_radius(kind, p))
    n = len(obstacles)
    return PrimitiveTable(
        kind=np.asarray(kinds, dtype=np.int64),
        centre=np.asarray([ob.position for ob in obstacles], dtype=np.float64).reshape(n, 3),
        rotation=np.asarray([ob.rotation() for ob in obstacles], dtype=np.float64).reshape(n, 3, 3),
        start=np.asarray(starts, dtype=np.int64),
        count=np.asarray(counts, dtype=np.int64),
        params=np.asarray(params, dtype=np.float64),
        clearance=np.asarray([ob.clearance for ob in obstacles], dtype=np.float64),
        radius=np.asarray(radii, dtype=np.float64),
    )


@nb.njit(cache=True, fastmath=True, inline="always")
def _segment_distance(px: float, pz: float, ax: float, az: float, bx: float, bz: float) -> float:
    ex, ez = bx - ax, bz - az
    wx, wz = px - ax, pz - az
    ee = ex * ex + ez * ez
    t = 0.0
    if ee > 0.0:
        t = min(max((wx * ex + wz * ez) / ee, 0.0), 1.0)
    dx, dz = wx - t * ex, wz - t * ez
    return np.sqrt(dx * dx + dz * dz)


@nb.njit(cache=True, fastmath=True)
def _profile_distance(rho: float, z: float, prm: np.ndarray, s: int, n: int) -> float:
    """Signed distance in the (rho, z) half-plane to the region 0 <= rho <= r(z)."""
    m = n // 2
    z0, r0 = prm[s], prm[s + 1]
    zn, rn = prm[s + n - 2], prm[s + n - 1]
    d = min(_segment_distance(rho, z, 0.0, z0, r0, z0), _segment_distance(rho, z, rn, zn, 0.0, zn))
    inside = False
    for j in range(m - 1):
        za, ra = prm[s + 2 * j], prm[s + 2 * j + 1]
        zb, rb = prm[s + 2 * j + 2], prm[s + 2 * j + 3]
        d = min(d, _segment_distance(rho, z, ra, za, rb, zb))
        if za <= z <= zb:
            inside = rho <= ra + (rb - ra) * (z - za) / (zb - za)
    return -d if inside else d


@nb.njit(cache=True, fastmath=True)
def _local_distance(kind: int, x: float, y: float, z: float, prm: np.ndarray, s: int, n: int):
    """Signed distance of a point given in the primitive's own frame."""
    if kind == BOX:
        qx, qy, qz = abs(x) - prm[s], abs(y) - prm[s + 1], abs(z) - prm[s + 2]
        ox, oy, oz = max(qx, 0.0), max(qy, 0.0), max(qz, 0.0)
        return np.sqrt(ox * ox + oy * oy + oz * oz) + min(max(qx, max(qy, qz)), 0.0)
    if kind == SPHERE:
        return np.sqrt(x * x + y * y + z * z) - prm[s]
    if kind == TORUS:
        q = np.sqrt(x * x + y * y) - prm[s]
        return np.sqrt(q * q + z * z) - prm[s + 1]
    if kind == CAPSULE:
        h = prm[s + 1]
        zc = z - min(max(z, -h), h)
        return np.sqrt(x * x + y * y + zc * zc) - prm[s]
    return _profile_distance(np.sqrt(x * x + y * y), z, prm, s, n)


@nb.njit(cache=True, fastmath=True)
def _union_distance(px, py, pz, kind, centre, rotation, start, count, params, clearance, radius):
    """Minimum over primitives of (distance - clearance); far primitives are culled by their
    bounding sphere, a lower bound of their distance."""
    best = np.inf
    for i in range(kind.shape[0]):
        dx, dy, dz = px - centre[i, 0], py - centre[i, 1], pz - centre[i, 2]
        if np.sqrt(dx * dx + dy * dy + dz * dz) - radius[i] - clearance[i] >= best:
            continue
        r = rotation[i]
        lx = r[0, 0] * dx + r[1, 0] * dy + r[2, 0] * dz
        ly = r[0, 1] * dx + r[1, 1] * dy + r[2, 1] * dz
        lz = r[0, 2] * dx + r[1, 2] * dy + r[2, 2] * dz
        d = _local_distance(kind[i], lx, ly, lz, params, start[i], count[i]) - clearance[i]
        best = min(best, d)
    return best


@nb.njit(cache=True, fastmath=True)
def _points_span(
    points, kind, centre, rotation, start, count, params, clearance, radius, out, a, b
):
    for i in range(a, b):
        out[i] = _union_distance(
            points[i, 0],
            points[i, 1],
            points[i, 2],
            kind,
            centre,
            rotation,
            start,
            count,
            params,
            clearance,
            radius,
        )


@nb.njit(cache=True, parallel=True)
def _points_parallel(points, kind, centre, rotation, start, count, params, clearance, radius, out):
    n, chunk = points.shape[0], 1024
    for c in nb.prange((n + chunk - 1) // chunk):
        a, b = c * chunk, min(n, (c + 1) * chunk)
        _points_span(
            points, kind, centre, rotation, start, count, params, clearance, radius, out, a, b
        )


#: Below this many points the threads cost more than they save.
PARALLEL_MIN_POINTS = 4096


@nb.njit(cache=True, parallel=True, fastmath=True)
def _grid_kernel(lo, spacing, kind, centre, rotation, start, count, params, clearance, radius, out):
    nx, ny, nz = out.shape
    for i in nb.prange(nx):
        x = lo[0] + i * spacing[0]
        for j in range(ny):
            y = lo[1] + j * spacing[1]
            for k in range(nz):
                z = lo[2] + k * spacing[2]
                d = _union_distance(
                    x, y, z, kind, centre, rotation, start, count, params, clearance, radius
                )
                out[i, j, k] = min(out[i, j, k], d)


def _args(t: PrimitiveTable) -> tuple[np.ndarray, ...]:
    return (t.kind, t.centre, t.rotation, t.start, t.count, t.params, t.clearance, t.radius)


def primitive_distance(table: PrimitiveTable, points: np.ndarray) -> np.ndarray:
    """Exact signed distance (M,) of points (M, 3) to the union of the primitives, each
    inflated by its clearance; +inf when the table is empty."""
    pts = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
    out = np.empty(len(pts))
    if len(table) == 0:
        out.fill(np.inf)
        return out
    if len(pts) >= PARALLEL_MIN_POINTS:
        _points_parallel(pts, *_args(table), out)
    else:
        _points_span(pts, *_args(table), out, 0, len(pts))
    return out


def primitive_distance_on_grid(
    table: PrimitiveTable, lo: np.ndarray, spacing: np.ndarray, out: np.ndarray
) -> None:
    """Lower ``out`` (a float32 grid, node (i, j, k) at lo + (i, j, k) * spacing) to the
    union distance of the primitives, in place."""
    if len(table):
        _grid_kernel(
            np.asarray(lo, np.float64), np.asarray(spacing, np.float64), *_args(table), out
        )
