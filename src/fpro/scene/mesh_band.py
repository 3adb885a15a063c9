"""Exact signed distances to watertight mesh obstacles near their surfaces.

Between its nodes the field interpolates trilinearly. Next to a convex mesh edge that
overestimates the clearance, the unsafe direction: the distance to a convex body is a convex
function, and a trilinear interpolant of a convex function lies above it (up to 1.5 mm at
5 mm voxels, docs/benchmarks.md). So where the grid says a point is within the exact band of
an obstacle (the largest pipe's collision radius plus a voxel), the field asks the meshes:

- each watertight body has a bounding volume hierarchy of its triangles (median split on the
  longest axis, four triangles a leaf); the nearest triangle is found by branch and bound;
- the sign comes from the angle-weighted pseudo-normal of the nearest feature (face, edge or
  vertex), exact for a closed manifold mesh (Baerentzen and Aanaes, IEEE TVCG 11(3), 2005);
- the bodies combine by the minimum of (signed distance - clearance), so overlapping bodies
  are a union; the scene's other obstacles (bounds walls, primitives, open meshes) enter as
  the 8 corner values of their own grid, kept only for the cells where they are near.

Hand-written (numba) because the query runs inside the field's compiled kernels, where no
library's mesh query can be called; trimesh's proximity queries are four orders of magnitude
slower per point (docs/benchmarks.md, "Collision field").
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields

import numba as nb
import numpy as np

from fpro.scene.meshes import MeshBody
from fpro.scene.triangle import nearest_on_triangle

#: The grid's value decides alone outside [-(band + A), band + A], A = GRID_ERROR_VOXELS
#: voxels. The field builds its closed meshes' nodes exact out to the band plus a voxel
#: (``NODE_MARGIN_VOXELS``), so the corners of any cell holding a point within the band
#: are exact, and the trilinear value of a 1-Lipschitz function with exact corners is within
#: half a cell diagonal (0.87 voxels) of the truth.
GRID_ERROR_VOXELS = 1.0
NODE_MARGIN_VOXELS = 1.0
#: Triangles per leaf of the hierarchy, and the traversal stack's depth.
LEAF_SIZE = 4
_STACK = 64


@dataclass(frozen=True, eq=False)
class MeshBand:
    """Hierarchies of the watertight bodies and the other obstacles' corner values.

    Node n spans ``node_lo[n]..node_hi[n]``; a leaf (``node_count[n] > 0``) holds triangles
    ``node_first[n] .. + node_count[n]``, an inner node has children ``node_first[n]`` and
    ``node_first[n] + 1``. Cell (i, j, k) spans nodes i..i+1, j..j+1, k..k+1 of the field;
    its key is ``(i * (ny - 1) + j) * (nz - 1) + k`` for a grid of (nx, ny, nz) nodes.
    """

    roots: np.ndarray  # (B,) int32 root node of each body
    body_lo: np.ndarray  # (B, 3) bounding box of each body
    body_hi: np.ndarray  # (B, 3)
    clearance: np.ndarray  # (B,) float64 each body's clearance, mm
    node_lo: np.ndarray  # (N, 3)
    node_hi: np.ndarray  # (N, 3)
    node_first: np.ndarray  # (N,) int32
    node_count: np.ndarray  # (N,) int32
    triangles: np.ndarray  # (T, 3, 3) float64, in leaf order
    normals: np.ndarray  # (T, 7, 3) pseudo-normals per region code of fpro.scene.triangle
    rest_keys: np.ndarray  # (R,) int64 sorted keys of the cells near other obstacles
    rest: np.ndarray  # (R, 8) float32 their grid at the corners, index di*4 + dj*2 + dk
    limits: np.ndarray  # (4,) float64, mm: exact band, grid-only threshold, grid error, reach

    def arrays(self) -> dict[str, np.ndarray]:
        """Every array by field name (for the field cache and the compiled kernels)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @property
    def nbytes(self) -> int:
        return sum(a.nbytes for a in self.arrays().values())


_CORNERS = np.array([[a, b, c] for a in (0, 1) for b in (0, 1) for c in (0, 1)])


def empty_band() -> MeshBand:
    """A band with no bodies: every query keeps the grid's value."""
    return MeshBand(
        roots=np.empty(0, np.int32), body_lo=np.empty((0, 3)), body_hi=np.empty((0, 3)),
        clearance=np.empty(0), node_lo=np.empty((0, 3)), node_hi=np.empty((0, 3)),
        node_first=np.empty(0, np.int32), node_count=np.empty(0, np.int32),
        triangles=np.empty((0, 3, 3)), normals=np.empty((0, 7, 3)),
        rest_keys=np.empty(0, np.int64), rest=np.empty((0, 8), np.float32),
        limits=np.array([-np.inf, -np.inf, 0.0, 0.0]),
    )  # fmt: skip


# --- the query (called from the field's compiled kernels) -------------------------------


@nb.njit(cache=True, inline="always")
def _box_d2(x, y, z, lo, hi):
    dx = max(lo[0] - x, 0.0, x - hi[0])
    dy = max(lo[1] - y, 0.0, y - hi[1])
    dz = max(lo[2] - z, 0.0, z - hi[2])
    return dx * dx + dy * dy + dz * dz


@nb.njit(cache=True)
def _nearest_signed(x, y, z, root, reach, node_lo, node_hi, node_first, node_count, tris,
                    normals, stack):  # fmt: skip
    """Signed distance from (x, y, z) to one body, or NaN when it is farther than reach;
    ``stack`` is scratch space (int32, at least the hierarchy's depth)."""
    stack[0] = root
    top = 1
    best = reach * reach
    found = False
    sign = 1.0
    while top > 0:
        top -= 1
        n = stack[top]
        if _box_d2(x, y, z, node_lo[n], node_hi[n]) >= best:
            continue
        count = node_count[n]
        if count > 0:
            first = node_first[n]
            for t in range(first, first + count):
                qx, qy, qz, region = nearest_on_triangle(x, y, z, tris[t])
                dx, dy, dz = x - qx, y - qy, z - qz
                d2 = dx * dx + dy * dy + dz * dz
                if d2 < best:
                    best = d2
                    found = True
                    nv = normals[t, region]
                    sign = 1.0 if dx * nv[0] + dy * nv[1] + dz * nv[2] >= 0.0 else -1.0
        else:
            a = node_first[n]
            da = _box_d2(x, y, z, node_lo[a], node_hi[a])
            db = _box_d2(x, y, z, node_lo[a + 1], node_hi[a + 1])
            near, far, d_far = (a, a + 1, db) if da <= db else (a + 1, a, da)
            if d_far < best:
                stack[top] = far
                top += 1
            stack[top] = near
            top += 1
    return sign * np.sqrt(best) if found else np.nan


@nb.njit(cache=True, inline="always")
def band_value(x, y, z, grid_value, key, tx, ty, tz, band, stack):
    """The exact signed distance at (x, y, z) in cell ``key`` (trilinear weights tx, ty,
    tz), or NaN where the grid's value stands (no obstacle within the search reach).
    ``band`` is :meth:`MeshBand.arrays`'s values in field order, as a tuple; ``stack`` is
    scratch space (:func:`new_stack`)."""
    (roots, body_lo, body_hi, clearance, node_lo, node_hi, node_first, node_count, tris,
     normals, rest_keys, rest, limits) = band  # fmt: skip
    # a body whose term is not within the grid's error of the grid's value cannot be the
    # minimum (nor change it), so it is searched only that far
    reach = min(abs(grid_value) + limits[2], limits[3])
    # clearly outside every body, every term is positive: once a term is known, another
    # body matters only if its surface is nearer than that term plus its clearance, so
    # the body with the nearest box goes first and bounds the others' searches
    outside = grid_value > limits[2]
    first = 0
    first_d2 = np.inf
    for b in range(roots.shape[0]):
        box = _box_d2(x, y, z, body_lo[b], body_hi[b])
        if box < first_d2:
            first, first_d2 = b, box
    best = np.inf
    for q in range(roots.shape[0]):
        b = first if q == 0 else (0 if q == first else q)  # body 0 and the nearest swapped
        r = reach + clearance[b]
        if outside and best + clearance[b] < r:
            r = best + clearance[b]
        if _box_d2(x, y, z, body_lo[b], body_hi[b]) >= r * r:
            continue
        d = _nearest_signed(x, y, z, roots[b], r, node_lo, node_hi, node_first, node_count,
                            tris, normals, stack)  # fmt: skip
        if not np.isnan(d):
            best = min(best, d - clearance[b])
    pos = np.searchsorted(rest_keys, key)
    if pos < rest_keys.shape[0] and rest_keys[pos] == key:
        c = rest[pos]
        c00 = c[0] + (c[1] - c[0]) * tz
        c01 = c[2] + (c[3] - c[2]) * tz
        c10 = c[4] + (c[5] - c[4]) * tz
        c11 = c[6] + (c[7] - c[6]) * tz
        c0 = c00 + (c01 - c00) * ty
        c1 = c10 + (c11 - c10) * ty
        best = min(best, c0 + (c1 - c0) * tx)
    # a body farther than the reach is not searched, so only values within it are exact
    return best if best <= reach else np.nan


@nb.njit(cache=True)
def new_stack():
    """Scratch space for :func:`band_value` (deeper than any hierarchy of under 2^60 leaves)."""
    return np.empty(_STACK, np.int32)


# --- building ---------------------------------------------------------------------------


def pseudo_normals(body: MeshBody) -> np.ndarray:
    """(T, 7, 3) unit pseudo-normals per triangle: the face normal, the angle-weighted
    normals of vertices a, b, c and the normals of edges ab, bc, ca (sum of the two faces)."""
    mesh = body.mesh
    faces = np.asarray(mesh.faces)
    face_n = np.asarray(mesh.face_normals, dtype=np.float64)
    vert = np.zeros((len(mesh.vertices), 3))
    weighted = face_n[:, None, :] * np.asarray(mesh.face_angles)[:, :, None]
    np.add.at(vert, faces.reshape(-1), weighted.reshape(-1, 3))
    edge = np.zeros((len(mesh.edges_unique), 3))
    inverse = np.asarray(mesh.edges_unique_inverse)  # edges per face in order ab, bc, ca
    np.add.at(edge, inverse, np.repeat(face_n, 3, axis=0))
    out = np.empty((len(faces), 7, 3))
    out[:, 0] = face_n
    out[:, 1:4] = vert[faces]
    out[:, 4:7] = edge[inverse].reshape(-1, 3, 3)
    norm = np.linalg.norm(out, axis=2, keepdims=True)
    return out / np.where(norm > 0, norm, 1.0)


@nb.njit(cache=True)
def _build_hierarchy(tris, leaf_size):
    """(order, node_lo, node_hi, node_first, node_count) of a median-split hierarchy; the
    leaves index ``order`` (triangles reordered so each leaf's are contiguous)."""
    n_tri = tris.shape[0]
    centre = np.empty((n_tri, 3))
    for t in range(n_tri):
        for a in range(3):
            centre[t, a] = (tris[t, 0, a] + tris[t, 1, a] + tris[t, 2, a]) / 3.0
    order = np.arange(n_tri)
    cap = max(2 * n_tri, 1)
    node_lo = np.empty((cap, 3))
    node_hi = np.empty((cap, 3))
    node_first = np.zeros(cap, np.int32)
    node_count = np.zeros(cap, np.int32)
    span_s = np.zeros(cap, np.int64)
    span_e = np.zeros(cap, np.int64)
    span_e[0] = n_tri
    n_nodes = 1
    todo = [0]
    while len(todo) > 0:
        n = todo.pop()
        s, e = span_s[n], span_e[n]
        lo = np.full(3, np.inf)
        hi = np.full(3, -np.inf)
        clo = np.full(3, np.inf)
        chi = np.full(3, -np.inf)
        for q in range(s, e):
            t = order[q]
            for a in range(3):
                for v in range(3):
                    lo[a] = min(lo[a], tris[t, v, a])
                    hi[a] = max(hi[a], tris[t, v, a])
                clo[a] = min(clo[a], centre[t, a])
                chi[a] = max(chi[a], centre[t, a])
        node_lo[n] = lo
        node_hi[n] = hi
        if e - s <= leaf_size:
            node_first[n] = s
            node_count[n] = e - s
            continue
        axis = int(np.argmax(chi - clo))
        part = order[s:e]
        order[s:e] = part[np.argsort(centre[part, axis], kind="mergesort")]
        mid = (s + e) // 2
        left = n_nodes
        n_nodes += 2
        node_first[n] = left
        node_count[n] = 0
        span_s[left], span_e[left] = s, mid
        span_s[left + 1], span_e[left + 1] = mid, e
        todo.append(left)
        todo.append(left + 1)
    return order, node_lo[:n_nodes], node_hi[:n_nodes], node_first[:n_nodes], \
        node_count[:n_nodes]  # fmt: skip


def build_mesh_band(
    bodies: Sequence[MeshBody], rest_grid: np.ndarray, lo: np.ndarray, spacing: np.ndarray,
    band_mm: float,
) -> MeshBand | None:
    """The band of the watertight ``bodies`` (None when there are none). ``rest_grid`` is the
    field of every other obstacle (walls, primitives, open meshes); ``band_mm`` is the field's
    exact band."""
    bodies = [b for b in bodies if b.watertight]
    if not bodies:
        return None
    h = float(spacing.max())
    error = GRID_ERROR_VOXELS * h
    grid_only = band_mm + error
    reach = grid_only + error  # the farthest a body that can be the minimum there can lie
    parts: dict[str, list[np.ndarray]] = {k: [] for k in ("lo", "hi", "first", "count", "tris",
                                                          "normals")}  # fmt: skip
    roots, node_offset, tri_offset = [], 0, 0
    for body in bodies:
        tris = body.triangles
        order, n_lo, n_hi, first, count = _build_hierarchy(tris, LEAF_SIZE)
        inner = count == 0
        parts["first"].append(np.where(inner, first + node_offset, first + tri_offset))
        parts["count"].append(count)
        parts["lo"].append(n_lo)
        parts["hi"].append(n_hi)
        parts["tris"].append(tris[order])
        parts["normals"].append(pseudo_normals(body)[order])
        roots.append(node_offset)
        node_offset += len(n_lo)
        tri_offset += len(tris)
    rest_keys, rest = _rest_corners(bodies, rest_grid, lo, spacing, reach)
    return MeshBand(
        roots=np.array(roots, np.int32),
        body_lo=np.array([b.mesh.bounds[0] for b in bodies], np.float64),
        body_hi=np.array([b.mesh.bounds[1] for b in bodies], np.float64),
        clearance=np.array([b.clearance for b in bodies], np.float64),
        node_lo=np.ascontiguousarray(np.concatenate(parts["lo"])),
        node_hi=np.ascontiguousarray(np.concatenate(parts["hi"])),
        node_first=np.concatenate(parts["first"]).astype(np.int32),
        node_count=np.concatenate(parts["count"]).astype(np.int32),
        triangles=np.ascontiguousarray(np.concatenate(parts["tris"])),
        normals=np.ascontiguousarray(np.concatenate(parts["normals"])),
        rest_keys=rest_keys, rest=rest,
        limits=np.array([band_mm, grid_only, error, reach]),
    )  # fmt: skip


def _rest_corners(bodies: Sequence[MeshBody], grid: np.ndarray, lo: np.ndarray,
                  spacing: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """(keys, corner values) of the cells within ``reach`` of a body's box where the other
    obstacles' grid comes below ``reach`` at a corner (elsewhere they cannot be the minimum
    of a value the band returns)."""
    cells = np.array(grid.shape) - 1
    keys = []
    for body in bodies:
        box_lo, box_hi = body.mesh.bounds
        c = body.clearance
        i0 = np.clip(np.floor((box_lo - reach - c - lo) / spacing).astype(int), 0, cells - 1)
        i1 = np.clip(np.ceil((box_hi + reach + c - lo) / spacing).astype(int), 0, cells - 1)
        sub = grid[i0[0]:i1[0] + 2, i0[1]:i1[1] + 2, i0[2]:i1[2] + 2]
        low = sub[:-1, :-1, :-1]
        for a, b, d in _CORNERS[1:]:
            low = np.minimum(low, sub[a:a + low.shape[0], b:b + low.shape[1], d:d + low.shape[2]])
        i, j, k = np.nonzero(low <= reach)
        keys.append(np.ravel_multi_index((i + i0[0], j + i0[1], k + i0[2]), tuple(cells)))
    unique = np.unique(np.concatenate(keys)).astype(np.int64)
    i, j, k = np.unravel_index(unique, tuple(cells))
    values = np.empty((len(unique), 8), np.float32)
    for col, (a, b, d) in enumerate(_CORNERS):
        values[:, col] = grid[i + a, j + b, k + d]
    return unique, values
