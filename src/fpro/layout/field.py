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
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fpro.layout.packed import PackedTubes
from fpro.layout.tubes import TubeSet
from fpro.scene import Scene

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
        pts = np.asarray(points, dtype=np.float64)
        lead = pts.shape[:-1]
        flat = np.ascontiguousarray(pts.reshape(-1, 3))
        base = np.asarray(self.base.distance(flat), dtype=np.float64).reshape(-1)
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
