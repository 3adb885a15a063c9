"""CAD mesh obstacles: loading with trimesh and signed distances on the field grid.

trimesh reads the files and voxelises open meshes; its point queries (rtree closest point,
ray containment) run at tens of thousands of points per second, far too slow for a field
of millions of nodes, so the distance kernels here are compiled (numba):

- exact point-triangle distances are scattered from each triangle to the grid nodes
  within a band of the surface (cost proportional to the surface, not the volume);
- the inside of a watertight mesh comes from ray parity along grid columns (one scan per
  triangle); an open mesh is voxelised and filled by trimesh instead, with a warning;
- beyond the band, inside a margin around the mesh, the distance comes from a Euclidean
  distance transform (scipy) of that inside/outside grid (accurate to about a voxel);
- beyond the margin, the distance to the mesh's bounding box is used: a lower bound, so
  collision tests and sphere tracing stay conservative.
"""

from __future__ import annotations

import hashlib
import warnings
from dataclasses import dataclass
from pathlib import Path

import numba as nb
import numpy as np
import trimesh
from scipy import ndimage

from fpro.errors import InputError
from fpro.scene.model import MeshObstacle
from fpro.scene.triangle import triangle_distance

#: Exact distances within this many voxels of a mesh surface, at least (the field widens
#: the band to the largest pipe's collision radius plus a voxel: ``mesh_distance_on_grid``).
BAND_VOXELS = 2.5
#: The distance transform covers this many voxels (at least MARGIN_MM) around the mesh.
MARGIN_VOXELS = 12
MARGIN_MM = 60.0
#: Column rays are shifted off the node lattice by this fraction of a voxel so they do not
#: run exactly through mesh edges and vertices that sit on round coordinates.
_RAY_JITTER = (1.234567e-4, 7.654321e-5)


@dataclass(frozen=True, eq=False)
class MeshBody:
    """A mesh obstacle placed in the scene (world coordinates, mm)."""

    mesh: trimesh.Trimesh
    label: str  # the file, as given, for messages
    clearance: float
    digest: str  # sha256 of the file bytes (part of the field cache key)

    @property
    def watertight(self) -> bool:
        return bool(self.mesh.is_watertight)

    @property
    def triangles(self) -> np.ndarray:
        """(T, 3, 3) float64 vertices of every face."""
        return np.ascontiguousarray(self.mesh.triangles, dtype=np.float64)


def load_mesh(ob: MeshObstacle, base_dir: Path, *, file: str, field: str) -> MeshBody:
    """Read ``ob.file`` (relative to ``base_dir``) and place it by scale and pose."""
    path = Path(ob.file)
    if not path.is_absolute():
        path = base_dir / path
    if not path.is_file():
        raise InputError("mesh file not found", file=file, field=f"{field}.file", value=ob.file)
    if path.suffix.lower() not in (".stl", ".obj", ".ply"):
        raise InputError(
            "mesh files must be .stl, .obj or .ply", file=file, field=f"{field}.file", value=ob.file
        )
    data = path.read_bytes()
    try:
        mesh = trimesh.load(path, force="mesh", process=True)
    except Exception as exc:  # trimesh raises many types on a bad file
        msg = " ".join(str(exc).split())[:120]
        raise InputError(
            f"cannot read mesh: {msg}", file=file, field=f"{field}.file", value=ob.file
        ) from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise InputError(
            "mesh file holds no triangles", file=file, field=f"{field}.file", value=ob.file
        )
    if not np.isfinite(mesh.vertices).all():
        raise InputError(
            "mesh has non-finite vertices", file=file, field=f"{field}.file", value=ob.file
        )
    transform = np.eye(4)
    transform[:3, :3] = ob.rotation() @ np.diag(np.broadcast_to(ob.scale, 3))
    transform[:3, 3] = ob.position
    mesh = mesh.copy()
    mesh.apply_transform(transform)
    return MeshBody(mesh, ob.file, ob.clearance, hashlib.sha256(data).hexdigest())


# --- compiled kernels -------------------------------------------------------------------


@nb.njit(cache=True)
def _band_kernel(tris, lo, spacing, band, out):
    """out[node] = min distance to the triangles, for nodes within ``band`` of each one."""
    nx, ny, nz = out.shape
    for t in range(tris.shape[0]):
        a, b, c = tris[t, 0], tris[t, 1], tris[t, 2]
        i0 = max(int(np.ceil((min(a[0], b[0], c[0]) - band - lo[0]) / spacing[0])), 0)
        i1 = min(int(np.floor((max(a[0], b[0], c[0]) + band - lo[0]) / spacing[0])), nx - 1)
        j0 = max(int(np.ceil((min(a[1], b[1], c[1]) - band - lo[1]) / spacing[1])), 0)
        j1 = min(int(np.floor((max(a[1], b[1], c[1]) + band - lo[1]) / spacing[1])), ny - 1)
        k0 = max(int(np.ceil((min(a[2], b[2], c[2]) - band - lo[2]) / spacing[2])), 0)
        k1 = min(int(np.floor((max(a[2], b[2], c[2]) + band - lo[2]) / spacing[2])), nz - 1)
        for i in range(i0, i1 + 1):
            x = lo[0] + i * spacing[0]
            for j in range(j0, j1 + 1):
                y = lo[1] + j * spacing[1]
                for k in range(k0, k1 + 1):
                    d = triangle_distance(x, y, lo[2] + k * spacing[2], tris[t])
                    # only within the band: a node beyond it may be nearer to a triangle
                    # whose box does not reach it, so a larger value here is not exact
                    if d <= band and d < out[i, j, k]:
                        out[i, j, k] = d


@nb.njit(cache=True)
def _parity_kernel(tris, lo, spacing, jitter, flips):
    """Flip flips[i, j, k] where the +z ray of column (i, j) crosses a triangle between
    nodes k-1 and k; a cumulative XOR along k then marks the inside of a closed surface."""
    nx, ny, nz = flips.shape
    for t in range(tris.shape[0]):
        ax, ay, az = tris[t, 0, 0], tris[t, 0, 1], tris[t, 0, 2]
        bx, by, bz = tris[t, 1, 0], tris[t, 1, 1], tris[t, 1, 2]
        cx, cy, cz = tris[t, 2, 0], tris[t, 2, 1], tris[t, 2, 2]
        det = (bx - ax) * (cy - ay) - (cx - ax) * (by - ay)
        if det == 0.0:
            continue  # parallel to the rays
        i0 = max(int(np.ceil((min(ax, bx, cx) - lo[0] - jitter[0]) / spacing[0])), 0)
        i1 = min(int(np.floor((max(ax, bx, cx) - lo[0] - jitter[0]) / spacing[0])), nx - 1)
        j0 = max(int(np.ceil((min(ay, by, cy) - lo[1] - jitter[1]) / spacing[1])), 0)
        j1 = min(int(np.floor((max(ay, by, cy) - lo[1] - jitter[1]) / spacing[1])), ny - 1)
        for i in range(i0, i1 + 1):
            x = lo[0] + i * spacing[0] + jitter[0]
            for j in range(j0, j1 + 1):
                y = lo[1] + j * spacing[1] + jitter[1]
                u = ((x - ax) * (cy - ay) - (cx - ax) * (y - ay)) / det
                v = ((bx - ax) * (y - ay) - (x - ax) * (by - ay)) / det
                if u < 0.0 or v < 0.0 or u + v > 1.0:
                    continue
                zc = az + u * (bz - az) + v * (cz - az)
                k = int(np.floor((zc - lo[2]) / spacing[2])) + 1
                if k < 0:
                    k = 0
                if k < nz:
                    flips[i, j, k] ^= 1


@nb.njit(cache=True)
def _ray_parity_points(tris, points, jitter):
    """True where a point is inside the closed surface (odd number of +z ray crossings)."""
    out = np.zeros(points.shape[0], dtype=np.bool_)
    for m in range(points.shape[0]):
        x, y, z = points[m, 0] + jitter[0], points[m, 1] + jitter[1], points[m, 2]
        count = 0
        for t in range(tris.shape[0]):
            ax, ay, az = tris[t, 0, 0], tris[t, 0, 1], tris[t, 0, 2]
            bx, by, bz = tris[t, 1, 0], tris[t, 1, 1], tris[t, 1, 2]
            cx, cy, cz = tris[t, 2, 0], tris[t, 2, 1], tris[t, 2, 2]
            det = (bx - ax) * (cy - ay) - (cx - ax) * (by - ay)
            if det == 0.0:
                continue
            u = ((x - ax) * (cy - ay) - (cx - ax) * (y - ay)) / det
            v = ((bx - ax) * (y - ay) - (x - ax) * (by - ay)) / det
            if u < 0.0 or v < 0.0 or u + v > 1.0:
                continue
            if az + u * (bz - az) + v * (cz - az) > z:
                count += 1
        out[m] = count % 2 == 1
    return out


@nb.njit(cache=True)
def _points_unsigned(tris, points):
    out = np.empty(points.shape[0])
    for m in range(points.shape[0]):
        best = np.inf
        x, y, z = points[m, 0], points[m, 1], points[m, 2]
        for t in range(tris.shape[0]):
            best = min(best, triangle_distance(x, y, z, tris[t]))
        out[m] = best
    return out


# --- public functions -------------------------------------------------------------------


def _open_mesh_inside(body: MeshBody, points: np.ndarray, pitch: float) -> np.ndarray:
    """Inside test of an open mesh: trimesh voxelises and fills it at ``pitch``."""
    grid = body.mesh.voxelized(pitch).fill()
    return np.asarray(grid.is_filled(points), dtype=bool)


def _jitter(spacing: np.ndarray) -> np.ndarray:
    return np.array(_RAY_JITTER) * spacing[:2]


def mesh_distance(body: MeshBody, points: np.ndarray, pitch: float = 5.0) -> np.ndarray:
    """Signed distance (M,) of a few points (M, 3) to the mesh, exact but O(M x triangles):
    for checks, not for the hot path. ``pitch`` voxelises open meshes for the sign."""
    pts = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
    tris = body.triangles
    d = _points_unsigned(tris, pts)
    if body.watertight:
        inside = _ray_parity_points(tris, pts, _jitter(np.array([pitch, pitch, pitch])))
    else:
        inside = _open_mesh_inside(body, pts, pitch)
    return np.where(inside, -d, d)


def mesh_distance_on_grid(
    body: MeshBody, lo: np.ndarray, spacing: np.ndarray, out: np.ndarray,
    band_mm: float = 0.0,
) -> None:
    """Lower ``out`` (float32 grid, node (i, j, k) at lo + (i, j, k) * spacing) to the signed
    distance of the mesh minus its clearance, in place. Node values are exact within
    ``max(band_mm, BAND_VOXELS voxels)`` of the surface."""
    h = float(spacing.max())
    band_width = max(float(band_mm), BAND_VOXELS * h)
    margin = max(MARGIN_VOXELS * h, MARGIN_MM) + body.clearance
    box_lo, box_hi = body.mesh.bounds
    shape = np.array(out.shape)
    i0 = np.clip(np.floor((box_lo - margin - lo) / spacing).astype(int), 0, shape - 1)
    i1 = np.clip(np.ceil((box_hi + margin - lo) / spacing).astype(int) + 1, 1, shape)
    sub_lo = lo + i0 * spacing
    sub_shape = tuple(int(n) for n in i1 - i0)
    tris = body.triangles

    band = np.full(sub_shape, np.inf)
    _band_kernel(tris, sub_lo, spacing, band_width, band)
    if body.watertight:
        flips = np.zeros(sub_shape, dtype=np.uint8)
        _parity_kernel(tris, sub_lo, spacing, _jitter(spacing), flips)
        inside = np.bitwise_xor.accumulate(flips, axis=2).astype(bool)
    else:
        warnings.warn(
            f"{body.label}: mesh is not watertight; voxelised and filled at {h:g} mm "
            "(an opening larger than a voxel leaves it hollow)",
            stacklevel=2,
        )
        axes = [sub_lo[a] + spacing[a] * np.arange(sub_shape[a]) for a in range(3)]
        nodes = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        inside = _open_mesh_inside(body, nodes, h).reshape(sub_shape)

    # Away from the band: distance transform to the nearest node of the other side, less
    # half a voxel for the surface lying between the two nodes.
    far_out = ndimage.distance_transform_edt(~inside, sampling=spacing) - h / 2
    far_in = ndimage.distance_transform_edt(inside, sampling=spacing) - h / 2
    unsigned = np.where(np.isfinite(band), band, np.where(inside, far_in, far_out))
    sdf = np.where(inside, -unsigned, unsigned) - body.clearance

    # Beyond the margin: distance to the bounding box (a lower bound).
    axes_d = []
    for a in range(3):
        x = lo[a] + spacing[a] * np.arange(out.shape[a])
        axes_d.append(np.maximum(np.maximum(box_lo[a] - x, x - box_hi[a]), 0.0))
    outer = out
    for i in range(out.shape[0]):
        row = np.sqrt(axes_d[0][i] ** 2 + axes_d[1][:, None] ** 2 + axes_d[2][None, :] ** 2)
        if i0[0] <= i < i1[0]:
            sub = sdf[i - i0[0]]
            row[i0[1] : i1[1], i0[2] : i1[2]] = sub + body.clearance
        np.minimum(outer[i], row - body.clearance, out=outer[i], casting="unsafe")
