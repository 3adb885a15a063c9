"""The composite collision field of a layout: the scene's field and the delivered tubes.

For the pipe being routed (collision radius r = d/2 + c, c its obstacle clearance), a
delivered tube i of radius r_i that must keep the surface gap g_i from it is an obstacle
whose distance is ``|p - axis_i| - r_i - g_i + c``: the routed pipe's axis is clear of it
(distance >= r) exactly when the two tube surfaces are at least g_i apart. The field is

    D(p) = min(scene field(p), min_i (|p - axis_i| - r_i - g_i + c))

with the tube terms exact (point-to-segment, ``fpro.layout.tubes``). To keep queries far
from every tube cheap, D is exact wherever D < :data:`REACH_MM` and at least ``REACH_MM``
elsewhere (a lower bound, so collision checks stay safe; with no delivered tube it is the
scene field unchanged). REACH_MM >= r + the search lattice's longest edge leaves the
lattice search's edge test unchanged (docs/layout.md). The field satisfies what
``fpro.route.route_pipe``, ``fpro.search`` and ``fpro.refine`` call: ``distance`` and
``collides`` (``fpro.refine.protocols.DistanceField``).

:class:`GriddedLayoutField` is the same field read from one grid (the scene field's nodes
lowered to D), for routing: a query then costs what a query of the scene's field costs,
where the exact tube terms cost about 8x more (docs/benchmarks.md, "Whole-engine layout").
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fpro.layout.packed import PackedTubes
from fpro.layout.tubes import TubeSet
from fpro.scene import CollisionField, Scene
from fpro.scene.field import distance_below

#: Distance (mm) below which the composite field is exact (module docstring).
REACH_MM = 100.0


class LayoutField:
    """The scene field ``base`` with the tubes of ``tubes`` as obstacles for one pipe.

    ``offsets[name]`` = r_i + g_i - c for every tube the pipe must keep clear of (a view:
    the tube set is shared, adding or removing a tube needs no rebuild).
    """

    def __init__(self, base: Any, tubes: TubeSet, offsets: dict[str, float],
                 reach_mm: float = REACH_MM) -> None:  # fmt: skip
        self.base = base
        self.tubes = tubes
        self.offsets = dict(offsets)
        self.reach_mm = float(reach_mm)
        self._packed: tuple[int, PackedTubes] | None = None

    def _pack(self) -> PackedTubes:
        """The tubes this pipe keeps clear of, packed (again only after the set changed)."""
        if self._packed is None or self._packed[0] != self.tubes.version:
            kept = [t for t in self.tubes if t.name in self.offsets]
            packed = PackedTubes.pack([t.axis for t in kept],
                                      [self.offsets[t.name] for t in kept])  # fmt: skip
            self._packed = (self.tubes.version, packed)
        return self._packed[1]

    def tube_distance(self, points: NDArray[np.float64], upper: float | NDArray[np.float64]
                      = np.inf) -> NDArray[np.float64]:  # fmt: skip
        """min_i (|p - axis_i| - offset_i) (M,) for points (M, 3); ``inf`` where every tube
        term exceeds ``upper`` (scalar or (M,)). ``inf`` with no tube."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        bound = np.broadcast_to(np.asarray(upper, dtype=np.float64), (len(pts),))
        out = self._pack().distance(pts, bound)
        return np.where(out < bound, out, np.inf)

    def distance(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """Composite signed distance (...,) of points (..., 3), mm (module docstring)."""
        return self.distance_below(points, np.inf)

    def distance_below(self, points: NDArray[np.float64], below: float) -> NDArray[np.float64]:
        """:meth:`distance` with the scene field's ``distance_below`` (exact mesh distances
        only where the value may lie below ``below``)."""
        pts = np.asarray(points, dtype=np.float64)
        lead = pts.shape[:-1]
        flat = np.ascontiguousarray(pts.reshape(-1, 3))
        base = np.asarray(distance_below(self.base, flat, below), dtype=np.float64).reshape(-1)
        if not any(t.name in self.offsets for t in self.tubes):
            return base.reshape(lead)
        capped = np.minimum(base, self.reach_mm)
        return np.minimum(capped, self.tube_distance(flat, capped)).reshape(lead)

    def collides(self, points: NDArray[np.float64], radius: float | NDArray[np.float64]
                 ) -> NDArray[np.bool_]:  # fmt: skip
        """bool (...,): composite distance < radius (a scalar or one per point)."""
        pts = np.asarray(points, dtype=np.float64)
        d = self.distance(pts)
        r = np.asarray(radius, dtype=np.float64)
        if r.size not in (1, d.size):
            raise ValueError(f"radius must be a scalar or one per point, got {r.size} values")
        return d < r.reshape(d.shape) if r.size > 1 else d < float(r.reshape(-1)[0])


class GriddedLayoutField(LayoutField):
    """:class:`LayoutField` whose ``distance`` and ``collides`` read one grid: a copy of
    the scene field's grid with each node lowered to D (the exact tube terms, capped at
    ``reach_mm``), interpolated like the scene's own obstacles (trilinear: at a voxel of
    h, at most about h^2 / (8 (r_i + g_i + r)) ~ 0.1 mm above D at the distance a pipe
    keeps from a tube, mm). Where the scene field has an exact mesh band
    (``fpro.scene.mesh_band``), a query takes the minimum with the scene field itself, so
    the band's exact mesh distances stay. ``tube_distance`` stays exact, so the delivered
    pipe's exact check (:class:`LayoutScene`) measures the tubes themselves. The grid is built once,
    when the field is made for one pipe against the tubes delivered at that time.
    """

    def __init__(self, base: CollisionField, tubes: TubeSet, offsets: dict[str, float],
                 reach_mm: float = REACH_MM) -> None:  # fmt: skip
        super().__init__(base, tubes, offsets, reach_mm)
        kept = [t for t in tubes if t.name in self.offsets]
        self._exact_meshes = getattr(base, "band", None) is not None
        self._grid: CollisionField | None = None
        if kept:
            self._grid = _lowered_grid(base, kept, self.offsets, self.reach_mm)

    def distance_below(self, points: NDArray[np.float64], below: float) -> NDArray[np.float64]:
        if self._grid is None:
            return super().distance_below(points, below)
        if self._exact_meshes:  # the grid alone would lose the base's exact mesh band
            return np.minimum(self._grid.distance(points),
                              self.base.distance_below(points, below))  # fmt: skip
        return self._grid.distance(points)

    def collides(self, points: NDArray[np.float64], radius: float | NDArray[np.float64]
                 ) -> NDArray[np.bool_]:  # fmt: skip
        if self._grid is None:
            return super().collides(points, radius)
        if self._exact_meshes:
            return self._grid.collides(points, radius) | self.base.collides(points, radius)
        return self._grid.collides(points, radius)


def _lowered_grid(base: CollisionField, kept: list[Any], offsets: dict[str, float],
                  reach: float) -> CollisionField:  # fmt: skip
    """``base``'s grid capped at ``reach`` and lowered, node by node, to each kept tube's
    exact term |p - axis| - offset within reach of the tube."""
    grid = np.minimum(base.grid, np.float32(reach))
    shape = np.array(grid.shape)
    for tube in kept:
        off = offsets[tube.name]
        lo_i = np.floor((tube.box[0] - off - reach - base.lo) / base.spacing).astype(int)
        hi_i = np.ceil((tube.box[1] + off + reach - base.lo) / base.spacing).astype(int) + 1
        lo_i, hi_i = np.clip(lo_i, 0, shape), np.clip(hi_i, 0, shape)
        if np.any(hi_i <= lo_i):
            continue
        packed = PackedTubes.pack([tube.axis], [off])
        y, z = (base.lo[a] + base.spacing[a] * np.arange(lo_i[a], hi_i[a]) for a in (1, 2))
        for i0 in range(lo_i[0], hi_i[0], _SLAB):  # a few x-planes at a time: bounded memory
            i1 = min(i0 + _SLAB, hi_i[0])
            x = base.lo[0] + base.spacing[0] * np.arange(i0, i1)
            nodes = np.stack(np.meshgrid(x, y, z, indexing="ij"), axis=-1).reshape(-1, 3)
            box = (slice(i0, i1), slice(lo_i[1], hi_i[1]), slice(lo_i[2], hi_i[2]))
            current = grid[box].astype(np.float64).reshape(-1)
            lowered = packed.distance(nodes, current)  # min(current, tube term)
            grid[box] = lowered.reshape(grid[box].shape).astype(np.float32)
    return CollisionField(grid, base.lo, base.spacing, key="layout")


#: x-planes of nodes measured at a time when a grid is lowered to the tubes.
_SLAB = 8


@dataclass(eq=False)
class LayoutScene(Scene):
    """The scene whose exact clearance check also measures the delivered tubes.

    ``fpro.route.route_pipe`` checks the delivered pipe with ``scene.exact_clearance(points,
    radius, field)``; given a :class:`LayoutField` this also takes the exact distance to
    each tube (surface gap minus the required gap), so a pipe that comes too close to
    another is closed again like one that touches an obstacle.
    """

    @classmethod
    def wrap(cls, scene: Scene) -> LayoutScene:
        """The same scene (shared data, nothing recomputed but cached properties)."""
        return cls(**{f.name: getattr(scene, f.name) for f in fields(Scene)})

    def exact_clearance(self, points: np.ndarray, radius: float, field: Any) -> float:
        """:meth:`Scene.exact_clearance` against the obstacles and the tubes of ``field``."""
        if not isinstance(field, LayoutField):
            return super().exact_clearance(points, radius, field)
        obstacles = super().exact_clearance(points, radius, field.base)
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        tubes = field.tube_distance(pts)
        return float(min(obstacles, float(tubes.min(initial=np.inf)) - radius))
