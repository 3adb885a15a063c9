"""The nearest point of a triangle to a point, with the feature it lies on (numba).

Scalar code (no temporary arrays), so it can sit in the field's hot path. The region code
names the nearest feature, for the pseudo-normal sign test of ``fpro.scene.mesh_band``:
0 the face, 1 / 2 / 3 the vertex a / b / c, 4 / 5 / 6 the edge ab / bc / ca.
"""

from __future__ import annotations

import numba as nb
import numpy as np

FACE, VERTEX_A, VERTEX_B, VERTEX_C, EDGE_AB, EDGE_BC, EDGE_CA = range(7)


@nb.njit(cache=True, inline="always")
def nearest_on_triangle(px, py, pz, tri):
    """(qx, qy, qz, region): the point of triangle ``tri`` (3, 3) nearest to p, by Voronoi
    regions (Ericson, Real-Time Collision Detection, 2005, Section 5.1.5)."""
    ax, ay, az = tri[0, 0], tri[0, 1], tri[0, 2]
    bx, by, bz = tri[1, 0], tri[1, 1], tri[1, 2]
    cx, cy, cz = tri[2, 0], tri[2, 1], tri[2, 2]
    abx, aby, abz = bx - ax, by - ay, bz - az
    acx, acy, acz = cx - ax, cy - ay, cz - az
    apx, apy, apz = px - ax, py - ay, pz - az
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    if d1 <= 0.0 and d2 <= 0.0:
        return ax, ay, az, VERTEX_A
    bpx, bpy, bpz = px - bx, py - by, pz - bz
    d3 = abx * bpx + aby * bpy + abz * bpz
    d4 = acx * bpx + acy * bpy + acz * bpz
    if d3 >= 0.0 and d4 <= d3:
        return bx, by, bz, VERTEX_B
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        v = d1 / (d1 - d3)
        return ax + v * abx, ay + v * aby, az + v * abz, EDGE_AB
    cpx, cpy, cpz = px - cx, py - cy, pz - cz
    d5 = abx * cpx + aby * cpy + abz * cpz
    d6 = acx * cpx + acy * cpy + acz * cpz
    if d6 >= 0.0 and d5 <= d6:
        return cx, cy, cz, VERTEX_C
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        w = d2 / (d2 - d6)
        return ax + w * acx, ay + w * acy, az + w * acz, EDGE_CA
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        return bx + w * (cx - bx), by + w * (cy - by), bz + w * (cz - bz), EDGE_BC
    den = va + vb + vc
    if den <= 0.0:  # a degenerate (zero-area) triangle that no branch above caught
        return ax, ay, az, VERTEX_A
    v = vb / den
    w = vc / den
    return ax + abx * v + acx * w, ay + aby * v + acy * w, az + abz * v + acz * w, FACE


@nb.njit(cache=True, inline="always")
def triangle_distance(px, py, pz, tri) -> float:
    """Euclidean distance from p to triangle ``tri`` (3, 3)."""
    qx, qy, qz, _ = nearest_on_triangle(px, py, pz, tri)
    dx, dy, dz = px - qx, py - qy, pz - qz
    return np.sqrt(dx * dx + dy * dy + dz * dz)
