"""The collision field: a signed distance grid over the scene (the paper's "layout potential
energy map", Section 4.1), its on-disk cache, and the batched queries of the hot path.

- :meth:`CollisionField.distance`: trilinear interpolation of the grid; negative inside
  obstacles; outside the bounds the (negative) distance to the bounds box.
- :meth:`CollisionField.collides`: a pipe-axis point collides when its distance is below
  diameter/2 + clearance (the indicator of Eq. 30).
- :meth:`CollisionField.ray_distances`: sphere tracing in K fixed directions up to a range,
  the observation d_t of Eq. (21).

The grid is float32 (half the memory of float64; distances are accurate to the voxel, far
coarser than float32's resolution). The scene bounds are walls: nodes carry the minimum of
the obstacle distance and the distance to the box, so the outside counts as obstacle.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
import warnings
from pathlib import Path
from typing import Any

import numba as nb
import numpy as np

from fpro.errors import FproError
from fpro.io import atomic_open
from fpro.scene.loader import Scene, load_scene
from fpro.scene.mesh_band import (
    NODE_MARGIN_VOXELS,
    MeshBand,
    band_value,
    build_mesh_band,
    empty_band,
    new_stack,
)
from fpro.scene.meshes import mesh_distance_on_grid
from fpro.scene.primitives import primitive_distance_on_grid

#: Bump when the grid contents would change for the same scene (invalidates caches).
FIELD_VERSION = 5
#: Default reach of the ray observation d_t (Eq. 21), mm.
DEFAULT_RAY_RANGE = 200.0
#: Sphere tracing stops when the distance falls below this fraction of a voxel.
_HIT_FRACTION = 0.02
_MAX_STEPS = 96


def default_cache_dir() -> Path:
    """``$FPRO_CACHE_DIR`` if set, else ``~/.cache/fpro``."""
    env = os.environ.get("FPRO_CACHE_DIR")
    return Path(env) if env else Path.home() / ".cache" / "fpro"


def default_ray_directions(k: int = 26) -> np.ndarray:
    """(K, 3) unit directions: for K = 26 the face, edge and corner neighbours of a voxel
    (the 3x3x3 stencil without its centre); otherwise a Fibonacci sphere of K points."""
    if k == 26:
        g = np.array([-1.0, 0.0, 1.0])
        d = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
        d = d[np.any(d != 0, axis=1)]
    else:
        if k < 1:
            raise ValueError("k must be positive")
        i = np.arange(k) + 0.5
        z = 1 - 2 * i / k
        phi = np.pi * (1 + 5**0.5) * i
        r = np.sqrt(1 - z * z)
        d = np.column_stack([r * np.cos(phi), r * np.sin(phi), z])
    return d / np.linalg.norm(d, axis=1, keepdims=True)


# --- compiled queries -------------------------------------------------------------------


@nb.njit(cache=True, fastmath=True, inline="always")
def _cell(grid, x, y, z, lo, inv):
    """(i, j, k, tx, ty, tz): the cell holding (x, y, z), in the box, and the weights in it."""
    nx, ny, nz = grid.shape
    fx = (x - lo[0]) * inv[0]
    fy = (y - lo[1]) * inv[1]
    fz = (z - lo[2]) * inv[2]
    i = min(int(fx), nx - 2)
    j = min(int(fy), ny - 2)
    k = min(int(fz), nz - 2)
    return i, j, k, fx - i, fy - j, fz - k


@nb.njit(cache=True, fastmath=True, inline="always")
def _sample(grid, x, y, z, lo, inv, hi):
    """Trilinear interpolation at (x, y, z); outside the box minus the distance to it."""
    if x < lo[0] or y < lo[1] or z < lo[2] or x > hi[0] or y > hi[1] or z > hi[2]:
        dx = max(lo[0] - x, 0.0, x - hi[0])
        dy = max(lo[1] - y, 0.0, y - hi[1])
        dz = max(lo[2] - z, 0.0, z - hi[2])
        return -np.sqrt(dx * dx + dy * dy + dz * dz)
    i, j, k, tx, ty, tz = _cell(grid, x, y, z, lo, inv)
    c00 = grid[i, j, k] + (grid[i, j, k + 1] - grid[i, j, k]) * tz
    c01 = grid[i, j + 1, k] + (grid[i, j + 1, k + 1] - grid[i, j + 1, k]) * tz
    c10 = grid[i + 1, j, k] + (grid[i + 1, j, k + 1] - grid[i + 1, j, k]) * tz
    c11 = grid[i + 1, j + 1, k] + (grid[i + 1, j + 1, k + 1] - grid[i + 1, j + 1, k]) * tz
    c0 = c00 + (c01 - c00) * ty
    c1 = c10 + (c11 - c10) * ty
    return c0 + (c1 - c0) * tx


@nb.njit(cache=True, inline="always")
def _sample_exact(grid, x, y, z, lo, inv, hi, band, stack, value):
    """The exact mesh distance inside the mesh band (``mesh_band``), else ``value`` (the
    point's :func:`_sample`)."""
    if x < lo[0] or y < lo[1] or z < lo[2] or x > hi[0] or y > hi[1] or z > hi[2]:
        return value
    grid_only = band[-1][1]
    if value > grid_only or value < -grid_only:
        return value
    _, ny, nz = grid.shape
    i, j, k, tx, ty, tz = _cell(grid, x, y, z, lo, inv)
    key = (i * (ny - 1) + j) * (nz - 1) + k
    exact = band_value(x, y, z, value, key, tx, ty, tz, band, stack)
    return value if np.isnan(exact) else exact


@nb.njit(cache=True)
def _distance_span(grid, points, lo, inv, hi, band, below, out, a, b):
    """Distances a..b; exact in the band only where the value may lie below ``below``."""
    stack = new_stack()
    error = band[-1][2]
    meshes = band[0].shape[0] > 0
    for m in range(a, b):
        x, y, z = points[m, 0], points[m, 1], points[m, 2]
        value = _sample(grid, x, y, z, lo, inv, hi)
        if meshes and value - below <= error:
            value = _sample_exact(grid, x, y, z, lo, inv, hi, band, stack, value)
        out[m] = value


@nb.njit(cache=True)
def _collides_span(grid, points, radius, lo, inv, hi, band, out, a, b):
    per_point = radius.shape[0] > 1
    stack = new_stack()
    error = band[-1][2]
    meshes = band[0].shape[0] > 0
    for m in range(a, b):
        r = radius[m] if per_point else radius[0]
        x, y, z = points[m, 0], points[m, 1], points[m, 2]
        d = _sample(grid, x, y, z, lo, inv, hi)
        if meshes and abs(d - r) <= error:  # only there can the exact value fall on the other side
            d = _sample_exact(grid, x, y, z, lo, inv, hi, band, stack, d)
        out[m] = d < r


@nb.njit(cache=True, fastmath=True)
def _ray_span(grid, points, dirs, max_range, eps, lo, inv, hi, out, a, b):
    """Sphere tracing of the rays a..b (ray q = point q // K, direction q % K)."""
    n_dirs = dirs.shape[0]
    for q in range(a, b):
        m = q // n_dirs
        k = q - m * n_dirs
        px, py, pz = points[m, 0], points[m, 1], points[m, 2]
        dx, dy, dz = dirs[k, 0], dirs[k, 1], dirs[k, 2]
        t = 0.0
        for _ in range(_MAX_STEPS):
            d = _sample(grid, px + t * dx, py + t * dy, pz + t * dz, lo, inv, hi)
            if d < eps:
                break
            t += d
            if t >= max_range:
                t = max_range
                break
        out[m, k] = t


# Threads only pay off for large batches: below these sizes (and on a busy machine far
# above them) waking the worker threads costs more than the queries.
PARALLEL_MIN_POINTS = 32_768
PARALLEL_MIN_RAYS = 4_096
_CHUNK = 8_192


@nb.njit(cache=True, parallel=True)
def _distance_parallel(grid, points, lo, inv, hi, band, below, out):
    n = points.shape[0]
    for c in nb.prange((n + _CHUNK - 1) // _CHUNK):
        a, b = c * _CHUNK, min(n, (c + 1) * _CHUNK)
        _distance_span(grid, points, lo, inv, hi, band, below, out, a, b)


@nb.njit(cache=True, parallel=True)
def _collides_parallel(grid, points, radius, lo, inv, hi, band, out):
    n = points.shape[0]
    for c in nb.prange((n + _CHUNK - 1) // _CHUNK):
        a, b = c * _CHUNK, min(n, (c + 1) * _CHUNK)
        _collides_span(grid, points, radius, lo, inv, hi, band, out, a, b)


@nb.njit(cache=True, parallel=True)
def _ray_parallel(grid, points, dirs, max_range, eps, lo, inv, hi, out):
    n = points.shape[0] * dirs.shape[0]
    chunk = 256
    for c in nb.prange((n + chunk - 1) // chunk):
        a, b = c * chunk, min(n, (c + 1) * chunk)
        _ray_span(grid, points, dirs, max_range, eps, lo, inv, hi, out, a, b)


def _points(points: np.ndarray) -> tuple[np.ndarray, tuple[int, ...]]:
    pts = np.asarray(points, dtype=np.float64)
    if pts.shape[-1:] != (3,):
        raise ValueError(f"points must have shape (..., 3), got {pts.shape}")
    return np.ascontiguousarray(pts.reshape(-1, 3)), pts.shape[:-1]


class CollisionField:
    """A signed distance grid: node (i, j, k) at ``lo + (i, j, k) * spacing``, mm; with a
    :class:`~fpro.scene.mesh_band.MeshBand`, exact near watertight mesh surfaces."""

    def __init__(
        self,
        grid: np.ndarray,
        lo: np.ndarray,
        spacing: np.ndarray,
        *,
        band: MeshBand | None = None,
        key: str = "",
        from_cache: bool = False,
        build_seconds: float = 0.0,
    ) -> None:
        if grid.ndim != 3 or min(grid.shape) < 2:
            raise ValueError(f"grid must be 3-D with at least 2 nodes per axis, got {grid.shape}")
        self.grid = np.ascontiguousarray(grid, dtype=np.float32)
        self.lo = np.asarray(lo, dtype=np.float64).copy()
        self.spacing = np.asarray(spacing, dtype=np.float64).copy()
        self.hi = self.lo + self.spacing * (np.array(self.grid.shape) - 1)
        self._inv = 1.0 / self.spacing
        self.band = band
        self._band = tuple((band or empty_band()).arrays().values())
        self.key = key
        self.from_cache = from_cache
        self.build_seconds = build_seconds

    @property
    def shape(self) -> tuple[int, int, int]:
        return self.grid.shape  # type: ignore[return-value]

    @property
    def memory_mb(self) -> float:
        return (self.grid.nbytes + (self.band.nbytes if self.band else 0)) / 2**20

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Signed distance (...,) of points (..., 3): trilinear (exact in the mesh band),
        negative inside obstacles, at most 0 outside the bounds."""
        return self.distance_below(points, np.inf)

    def distance_below(self, points: np.ndarray, below: float) -> np.ndarray:
        """:meth:`distance`, exact in the mesh band only where the value may lie below
        ``below`` mm; above it the grid's value, within a voxel of the truth (for hinge
        penalties that vanish above ``below``: their value is the same)."""
        pts, lead = _points(points)
        out = np.empty(len(pts))
        args = (self.grid, pts, self.lo, self._inv, self.hi, self._band, float(below), out)
        if len(pts) >= PARALLEL_MIN_POINTS:
            _distance_parallel(*args)
        else:
            _distance_span(*args, 0, len(pts))
        return out.reshape(lead)

    def collides(self, points: np.ndarray, radius: float | np.ndarray) -> np.ndarray:
        """bool (...,): distance < radius, with radius = diameter/2 + clearance, a scalar or
        one per point (Eq. 30's indicator)."""
        pts, lead = _points(points)
        r = np.ascontiguousarray(np.asarray(radius, dtype=np.float64).reshape(-1))
        if r.size not in (1, len(pts)):
            raise ValueError(f"radius must be a scalar or one per point, got {r.size} values")
        out = np.empty(len(pts), dtype=np.bool_)
        args = (self.grid, pts, r, self.lo, self._inv, self.hi, self._band, out)
        if len(pts) >= PARALLEL_MIN_POINTS:
            _collides_parallel(*args)
        else:
            _collides_span(*args, 0, len(pts))
        return out.reshape(lead)

    def ray_distances(
        self,
        points: np.ndarray,
        directions: np.ndarray | None = None,
        max_range: float = DEFAULT_RAY_RANGE,
    ) -> np.ndarray:
        """(..., K) free distance along each direction (sphere tracing), capped at
        ``max_range``; 0 from a point inside an obstacle. The observation d_t of Eq. (21)."""
        pts, lead = _points(points)
        dirs = default_ray_directions() if directions is None else np.asarray(directions, float)
        if dirs.ndim != 2 or dirs.shape[1] != 3:
            raise ValueError(f"directions must have shape (K, 3), got {dirs.shape}")
        dirs = np.ascontiguousarray(dirs / np.linalg.norm(dirs, axis=1, keepdims=True))
        out = np.empty((len(pts), len(dirs)))
        eps = _HIT_FRACTION * float(self.spacing.min())
        args = (self.grid, pts, dirs, float(max_range), eps, self.lo, self._inv, self.hi, out)
        if out.size >= PARALLEL_MIN_RAYS:
            _ray_parallel(*args)
        else:
            _ray_span(*args, 0, out.size)
        return out.reshape(*lead, len(dirs))

    def gradient(self, points: np.ndarray) -> np.ndarray:
        """(..., 3) central-difference gradient of the distance (points away from obstacles)."""
        pts, lead = _points(points)
        h = 0.5 * self.spacing
        g = np.empty_like(pts)
        for a in range(3):
            step = np.zeros(3)
            step[a] = h[a]
            g[:, a] = (self.distance(pts + step) - self.distance(pts - step)) / (2 * h[a])
        return g.reshape(*lead, 3)


def distance_below(field: Any, points: np.ndarray, below: float
                   ) -> np.ndarray:  # fmt: skip
    """``field.distance(points)``, allowed to skip exact evaluation where the value lies
    above ``below`` mm (``CollisionField.distance_below``); fields without that method
    answer exactly everywhere."""
    method = getattr(field, "distance_below", None)
    return field.distance(points) if method is None else method(points, below)


# --- building and caching ---------------------------------------------------------------


def grid_layout(
    scene: Scene, max_memory_mb: float | None = None
) -> tuple[tuple[int, int, int], np.ndarray]:
    """Node counts and spacing of the field: the scene resolution, coarsened (with a
    warning) until the float32 grid fits ``max_memory_mb`` (default: the scene's)."""
    lo, hi = scene.bounds
    budget = scene.spec.max_memory_mb if max_memory_mb is None else max_memory_mb
    res = scene.resolution
    while True:
        shape = tuple(int(n) for n in np.ceil((hi - lo) / res - 1e-9).astype(int) + 1)
        mb = 4 * int(np.prod(shape)) / 2**20
        if mb <= budget:
            break
        res *= max((mb / budget) ** (1 / 3), 1.01)
    if res != scene.resolution:
        warnings.warn(
            f"{scene.source}: a {scene.resolution:g} mm field needs more than "
            f"max_memory_mb = {budget:g}; coarsened to {res:.3g} mm",
            stacklevel=3,
        )
    shape = tuple(max(n, 2) for n in shape)
    spacing = (hi - lo) / (np.array(shape) - 1)
    return shape, spacing  # type: ignore[return-value]


def exact_band_mm(scene: Scene, voxel_mm: float) -> float:
    """How far from a mesh surface the field's nodes hold exact distances: the largest
    pipe's collision radius (d/2 + clearance) plus one voxel, so every node a pipe's
    collision test reads near a surface is exact (trilinear interpolation between nodes
    aside)."""
    radius = max((task.radius for task in scene.tasks.values()), default=0.0)
    return radius + voxel_mm


def build_field(scene: Scene, max_memory_mb: float | None = None) -> CollisionField:
    """Compute the signed distance grid of ``scene`` (no cache)."""
    return _build(scene, *grid_layout(scene, max_memory_mb))


def _build(scene: Scene, shape: tuple[int, int, int], spacing: np.ndarray) -> CollisionField:
    t0 = time.perf_counter()
    lo, hi = scene.bounds
    axes = [lo[a] + spacing[a] * np.arange(shape[a]) for a in range(3)]
    wall = [np.minimum(x - lo[a], hi[a] - x) for a, x in enumerate(axes)]
    grid = np.minimum(
        np.minimum(wall[0][:, None, None], wall[1][None, :, None]), wall[2][None, None, :]
    ).astype(np.float32)
    primitive_distance_on_grid(scene.primitives, lo, spacing, grid)
    band = exact_band_mm(scene, float(spacing.max()))
    closed = [body for body in scene.meshes if body.watertight]
    for body in scene.meshes:
        if not body.watertight:
            mesh_distance_on_grid(body, lo, spacing, grid, band + body.clearance)
    mesh_band = build_mesh_band(closed, grid, lo, spacing, band)  # before the closed meshes
    node_band = band + NODE_MARGIN_VOXELS * float(spacing.max())  # mesh_band's error bound
    for body in closed:
        mesh_distance_on_grid(body, lo, spacing, grid, node_band + body.clearance)
    return CollisionField(grid, lo, spacing, band=mesh_band, key=field_key(scene, shape),
                          build_seconds=time.perf_counter() - t0)  # fmt: skip


def field_key(scene: Scene, shape: tuple[int, int, int]) -> str:
    """Cache key: the scene's content hash (file and meshes), the grid and FIELD_VERSION."""
    text = f"{scene.digest}|{shape}|v{FIELD_VERSION}"
    return hashlib.sha256(text.encode()).hexdigest()


def _checksum(*arrays: np.ndarray) -> str:
    digest = hashlib.blake2b(digest_size=16)
    for array in arrays:
        if array.size:
            digest.update(memoryview(np.ascontiguousarray(array)).cast("B"))
    return digest.hexdigest()


_BAND_PREFIX = "band_"


def cache_stem(text: str, limit: int = 40) -> str:
    """``text`` as part of a cache file name: letters, digits, - and _ only, at most
    ``limit`` characters."""
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in text)[:limit]


def _cache_path(cache_dir: Path, scene: Scene, key: str) -> Path:
    return cache_dir / f"field-{cache_stem(scene.name)}-{key[:24]}.npz"


def _load_cached(path: Path, key: str) -> CollisionField | None:
    """The cached field, or None when it is missing, stale or corrupt (never trusted)."""
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            grid = data["grid"]
            lo, spacing = data["lo"], data["spacing"]
            parts = {name[len(_BAND_PREFIX):]: data[name] for name in data.files
                     if name.startswith(_BAND_PREFIX)}  # fmt: skip
        band = MeshBand(**parts) if parts else None
        ok = (
            meta.get("key") == key
            and grid.dtype == np.float32
            and grid.ndim == 3
            and list(grid.shape) == meta.get("shape")
            and lo.shape == (3,)
            and spacing.shape == (3,)
            and meta.get("checksum") == _checksum(grid, *(band.arrays().values() if band else ()))
        )
    except Exception:  # truncated zip, bad header, bad JSON...: rebuild
        ok = False
    if not ok:
        warnings.warn(f"{path}: field cache is corrupt or stale; rebuilding", stacklevel=3)
        return None
    return CollisionField(grid, lo, spacing, band=band, key=key, from_cache=True)


def _save(path: Path, field: CollisionField) -> None:
    band = field.band.arrays() if field.band else {}
    meta = {
        "key": field.key,
        "shape": list(field.shape),
        "checksum": _checksum(field.grid, *band.values()),
        "version": FIELD_VERSION,
    }
    try:
        with atomic_open(path, "wb") as handle:
            np.savez(
                handle,
                grid=field.grid,
                lo=field.lo,
                spacing=field.spacing,
                meta=np.array(json.dumps(meta)),
                **{_BAND_PREFIX + name: array for name, array in band.items()},
            )
    except (OSError, FproError) as exc:
        warnings.warn(f"{path}: cannot write the field cache ({exc})", stacklevel=3)


def load_field(
    scene: Scene | str | Path,
    cache_dir: str | Path | None = None,
    *,
    max_memory_mb: float | None = None,
    use_cache: bool = True,
) -> CollisionField:
    """The collision field of ``scene``, loaded from the on-disk cache when a valid entry
    exists, else built and cached (atomically). ``cache_dir`` defaults to
    :func:`default_cache_dir`."""
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    shape, spacing = grid_layout(scene, max_memory_mb)
    key = field_key(scene, shape)
    path = _cache_path(Path(cache_dir) if cache_dir else default_cache_dir(), scene, key)
    if use_cache:
        cached = _load_cached(path, key)
        if cached is not None:
            return cached
    field = _build(scene, shape, spacing)
    if use_cache:
        _save(path, field)
    return field
