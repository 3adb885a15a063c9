"""The lattice search: a pipe designer's grid router, and the lower PL reference.

Method (documented choices; the paper has no search baseline):

1. Port directions imposed: straight stubs of ``stub_mm`` out of each port (the start
   along its direction, the target along its outward direction).
2. A* on a lattice of ``lattice_mm`` over the scene bounds, 26-connected, Euclidean edge
   costs and heuristic (consistent, so the first goal popped is optimal on the lattice).
   A node is free when the field distance is at least the tube radius r = diameter/2 +
   clearance; an edge u-v of length l is free when (d(u) + d(v) - l) / 2 >= r, which
   bounds the distance along the whole edge from below (the distance is 1-Lipschitz), so
   lattice routes are collision-free without sampling. The stub ends join the lattice
   through straight, sampled links to the free nodes within two lattice steps. When no
   route exists the search is repeated once on half the lattice step.
3. Shortcutting (string pulling) with sampled collision checks at r + margin for each
   ``shortcut_margins_mm``: from each kept vertex, the farthest later vertex in line of
   sight.
4. Fillet arcs at every corner with radius ``R_min`` (Eq. 11 holds on them: kappa =
   1/R_min, tau = 0) where the neighbouring legs are long enough and the arc is
   collision-free; otherwise the largest radius that fits, halved until collision-free
   (down to ``min_fillet_mm``). The centre line is G1 (lines and arcs).
5. Candidates: one per stub length (``stubs_mm``; longer stubs leave room for R_min
   fillets at the ports) and shortcut margin. The route kept is collision-free first,
   then the shortest (``prefer="length"``, the default: the lower reference for PL) or
   the lowest MVR, then the shortest (``prefer="manufacturable"``); the metrics carry
   both choices' PL and MVR (``shortest_*``, ``manufacturable_*``). PL, CFI and MVR are
   measured like every other row (``fpro.env.metrics``: 1 mm samples,
   analytic kappa and tau).

The A* loop is hand-written in numba (``scipy.sparse.csgraph`` needs the whole graph as a
sparse matrix: about 60 M edges for the aeroengine's 10 mm lattice, and no heuristic).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal

import numba as nb
import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from fpro.env.config import EnvConfig
from fpro.env.metrics import centreline_metrics
from fpro.env.task import RoutingTask
from fpro.errors import FproError
from fpro.scene import load_field, load_scene
from fpro.scene.field import distance_below

#: Turns smaller than this (radians) are straight: no fillet.
_STRAIGHT_TURN = 1e-9
#: Turns are capped just below a U-turn, where the tangent length tan(theta/2) diverges.
_MAX_TURN = math.pi - 1e-6


class SearchConfig(BaseModel):
    """Settings of the search reference (mm)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    lattice_mm: float = Field(10.0, gt=0, description="A* lattice step")
    stubs_mm: tuple[float, ...] = Field(
        (30.0, 60.0, 100.0, 150.0, 200.0, 300.0),
        min_length=1,
        description="port stub lengths tried (longer ones leave room for R_min fillets)",
    )
    check_spacing_mm: float = Field(1.0, gt=0, description="sample step of collision checks")
    shortcut_margins_mm: tuple[float, ...] = Field(
        (0.0, 5.0, 10.0, 20.0, 40.0), min_length=1, description="extra clearance tried"
    )
    fillet_radius_mm: float | None = Field(None, gt=0, description="None: the scene's R_min")
    min_fillet_mm: float = Field(1.0, gt=0, description="smallest fillet radius tried")
    refine_on_failure: bool = Field(True, description="retry on half the lattice step")
    prefer: Literal["length", "manufacturable"] = Field(
        "length", description="the candidate kept: shortest, or lowest MVR (then shortest)"
    )
    widen_mm: float = Field(
        0.0, ge=0, description="clearance added to the tube's own while searching: a wider "
        "corridor, with room for R_min bends (the route is still a route for the real tube)"
    )


# --- A* ------------------------------------------------------------------------------------


@nb.njit(cache=True, inline="always")
def _heap_push(keys, vals, size, key, val):
    if size == keys.shape[0]:
        grown_k = np.empty(2 * size, keys.dtype)
        grown_v = np.empty(2 * size, vals.dtype)
        grown_k[:size] = keys
        grown_v[:size] = vals
        keys, vals = grown_k, grown_v
    i = size
    keys[i], vals[i] = key, val
    while i > 0:
        parent = (i - 1) // 2
        if keys[parent] <= keys[i]:
            break
        keys[i], keys[parent] = keys[parent], keys[i]
        vals[i], vals[parent] = vals[parent], vals[i]
        i = parent
    return keys, vals, size + 1


@nb.njit(cache=True, inline="always")
def _heap_pop(keys, vals, size):
    key, val = keys[0], vals[0]
    size -= 1
    keys[0], vals[0] = keys[size], vals[size]
    i = 0
    while True:
        left = 2 * i + 1
        if left >= size:
            break
        child = left
        if left + 1 < size and keys[left + 1] < keys[left]:
            child = left + 1
        if keys[i] <= keys[child]:
            break
        keys[i], keys[child] = keys[child], keys[i]
        vals[i], vals[child] = vals[child], vals[i]
        i = child
    return key, val, size


@nb.njit(cache=True)
def _astar(dist, radius, step, goal_xyz, lo, src_idx, src_cost, goal_cost):
    """A* over the lattice ``dist`` (nx, ny, nz); returns (goal node or -1, parents, expanded).

    Multi-source (``src_idx`` with start costs ``src_cost``); a node v is a goal when
    ``goal_cost[v]`` is finite (it equals the heuristic there, so the first goal popped
    is optimal).
    """
    nx, ny, nz = dist.shape
    flat = dist.ravel()
    n = flat.size
    g = np.full(n, np.inf)
    parent = np.full(n, -1, np.int64)
    closed = np.zeros(n, np.bool_)
    keys = np.empty(1024)
    vals = np.empty(1024, np.int64)
    size = 0
    offsets = np.empty((26, 3), np.int64)
    lengths = np.empty(26)
    m = 0
    for di in range(-1, 2):
        for dj in range(-1, 2):
            for dk in range(-1, 2):
                if di == 0 and dj == 0 and dk == 0:
                    continue
                offsets[m, 0], offsets[m, 1], offsets[m, 2] = di, dj, dk
                lengths[m] = step * math.sqrt(di * di + dj * dj + dk * dk)
                m += 1
    for q in range(src_idx.size):
        v = src_idx[q]
        if src_cost[q] < g[v]:
            g[v] = src_cost[q]
            i, rem = v // (ny * nz), v % (ny * nz)
            j, k = rem // nz, rem % nz
            hx = lo[0] + i * step - goal_xyz[0]
            hy = lo[1] + j * step - goal_xyz[1]
            hz = lo[2] + k * step - goal_xyz[2]
            keys, vals, size = _heap_push(
                keys, vals, size, g[v] + math.sqrt(hx * hx + hy * hy + hz * hz), v
            )
    expanded = 0
    while size > 0:
        _, u, size = _heap_pop(keys, vals, size)
        if closed[u]:
            continue
        closed[u] = True
        expanded += 1
        if goal_cost[u] < np.inf:
            return u, parent, expanded
        i, rem = u // (ny * nz), u % (ny * nz)
        j, k = rem // nz, rem % nz
        du = flat[u]
        for m in range(26):
            a, b, c = i + offsets[m, 0], j + offsets[m, 1], k + offsets[m, 2]
            if a < 0 or b < 0 or c < 0 or a >= nx or b >= ny or c >= nz:
                continue
            v = (a * ny + b) * nz + c
            if closed[v] or 0.5 * (du + flat[v] - lengths[m]) < radius:
                continue
            cost = g[u] + lengths[m]
            if cost < g[v]:
                g[v] = cost
                parent[v] = u
                hx = lo[0] + a * step - goal_xyz[0]
                hy = lo[1] + b * step - goal_xyz[1]
                hz = lo[2] + c * step - goal_xyz[2]
                keys, vals, size = _heap_push(
                    keys, vals, size, cost + math.sqrt(hx * hx + hy * hy + hz * hz), v
                )
    return -1, parent, expanded


# --- segments, polylines, fillets ----------------------------------------------------------


def segments_free(
    starts: np.ndarray, ends: np.ndarray, field: Any, radius: float, spacing: float
) -> np.ndarray:
    """(k,) True where the straight segment starts[i] -> ends[i] is collision-free at
    ``radius`` (samples at most ``spacing`` apart, both ends included)."""
    starts, ends = np.atleast_2d(starts), np.atleast_2d(ends)
    counts = np.ceil(np.linalg.norm(ends - starts, axis=1) / spacing).astype(np.int64) + 1
    seg = np.repeat(np.arange(len(starts)), counts)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    u = (np.arange(counts.sum()) - first[seg]) / np.maximum(counts[seg] - 1, 1)
    pts = starts[seg] + u[:, None] * (ends - starts)[seg]
    hit = np.asarray(field.collides(pts, radius))
    return ~np.logical_or.reduceat(hit, first)


def shortcut(points: np.ndarray, field: Any, radius: float, spacing: float) -> np.ndarray:
    """Greedy string pulling: from each kept vertex, the farthest later vertex whose
    segment is free at ``radius`` (the next vertex when none is)."""
    keep = [0]
    i = 0
    while i < len(points) - 1:
        later = np.arange(i + 1, len(points))
        free = segments_free(np.repeat(points[i][None], len(later), 0), points[later], field,
                             radius, spacing)  # fmt: skip
        free[0] = True
        i = int(later[np.flatnonzero(free)[-1]])
        keep.append(i)
    return points[keep]


@dataclass(frozen=True)
class Fillet:
    """A circular arc at a polyline corner: centre, radius, start radius vector, the
    incoming direction at its start and its angle (the turn)."""

    centre: np.ndarray
    radius: float
    e1: np.ndarray
    u1: np.ndarray
    angle: float

    def points(self, psi: np.ndarray) -> np.ndarray:
        psi = np.asarray(psi, float)[:, None]
        return self.centre + np.cos(psi) * self.e1 + np.sin(psi) * self.radius * self.u1

    def tangents(self, psi: np.ndarray) -> np.ndarray:
        psi = np.asarray(psi, float)[:, None]
        return -np.sin(psi) * self.e1 / self.radius + np.cos(psi) * self.u1


def _fillet(vertex: np.ndarray, u1: np.ndarray, u2: np.ndarray, radius: float) -> Fillet:
    turn = min(float(np.arctan2(np.linalg.norm(np.cross(u1, u2)), u1 @ u2)), _MAX_TURN)
    bisector = (u2 - u1) / np.linalg.norm(u2 - u1)
    centre = vertex + radius / math.cos(0.5 * turn) * bisector
    start = vertex - radius * math.tan(0.5 * turn) * u1
    return Fillet(centre, radius, start - centre, u1, turn)


@dataclass(frozen=True)
class Centreline:
    """Lines and arcs sampled at arc lengths ``s`` with analytic kappa (0 or 1/R), tau = 0."""

    s: np.ndarray
    xyz: np.ndarray
    tangent: np.ndarray
    kappa: np.ndarray
    tau: np.ndarray
    radii: np.ndarray  # fillet radius per corner (0: straight corner)


def fillet_polyline(
    points: np.ndarray, field: Any, radius: float, r_fillet: float, config: SearchConfig
) -> Centreline:
    """Round every corner of ``points`` (module docstring, step 4) and sample at 1 mm."""
    legs = np.diff(points, axis=0)
    leg_len = np.linalg.norm(legs, axis=1)
    dirs = legs / leg_len[:, None]
    corners = len(points) - 2
    turns = np.array([min(float(np.arctan2(np.linalg.norm(np.cross(dirs[i], dirs[i + 1])),
                                           dirs[i] @ dirs[i + 1])), _MAX_TURN)
                      for i in range(corners)])  # fmt: skip
    half_tan = np.tan(0.5 * turns)
    want = r_fillet * half_tan  # tangent lengths at r_fillet
    # leg budget: interior legs are shared by two corners in proportion to their wants;
    # the first and last legs (the port stubs) belong to one corner
    allowed = np.empty(corners)
    for c in range(corners):
        before = leg_len[c] if c == 0 else leg_len[c] * want[c] / max(want[c - 1] + want[c], 1e-300)
        after = (
            leg_len[c + 1]
            if c == corners - 1
            else leg_len[c + 1] * want[c] / max(want[c] + want[c + 1], 1e-300)
        )
        allowed[c] = min(want[c], before, after)
    radii = np.where(turns > _STRAIGHT_TURN, allowed / np.maximum(half_tan, 1e-300), 0.0)
    fillets: list[Fillet | None] = []
    for c in range(corners):
        if radii[c] <= 0.0:
            fillets.append(None)
            continue
        while True:
            arc = _fillet(points[c + 1], dirs[c], dirs[c + 1], float(radii[c]))
            n = max(2, math.ceil(arc.radius * arc.angle / config.check_spacing_mm) + 1)
            pts = arc.points(np.linspace(0.0, arc.angle, n))
            if not np.asarray(field.collides(pts, radius)).any():
                break
            if radii[c] * 0.5 < config.min_fillet_mm:
                break  # the smallest arc; a collision here is reported by the metrics
            radii[c] *= 0.5
        fillets.append(arc)
    return _sample_pieces(points, dirs, turns, radii, fillets)


def _sample_pieces(
    points: np.ndarray,
    dirs: np.ndarray,
    turns: np.ndarray,
    radii: np.ndarray,
    fillets: list[Fillet | None],
    spacing: float = 1.0,
) -> Centreline:
    """Samples of line, arc, line, ... at arc lengths 0, spacing, ..., plus the end."""
    tangent_len = radii * np.tan(0.5 * turns)
    pieces: list[tuple[str, Any, float]] = []  # (kind, data, length)
    for leg in range(len(dirs)):
        a = points[leg] + (tangent_len[leg - 1] if leg > 0 else 0.0) * dirs[leg]
        b = points[leg + 1] - (tangent_len[leg] if leg < len(radii) else 0.0) * dirs[leg]
        pieces.append(("line", (a, dirs[leg]), float(np.linalg.norm(b - a))))
        if leg < len(fillets) and fillets[leg] is not None:
            arc = fillets[leg]
            pieces.append(("arc", arc, arc.radius * arc.angle))
    lengths = np.array([p[2] for p in pieces])
    cum = np.concatenate([[0.0], np.cumsum(lengths)])
    total = float(cum[-1])
    s = np.append(np.arange(math.ceil(total / spacing * (1.0 - 1e-12))) * spacing, total)
    which = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(pieces) - 1)
    xyz, tangent = np.empty((len(s), 3)), np.empty((len(s), 3))
    kappa = np.zeros(len(s))
    for q, (kind, data, _) in enumerate(pieces):
        rows = which == q
        local = s[rows] - cum[q]
        if kind == "line":
            start, d = data
            xyz[rows] = start + local[:, None] * d
            tangent[rows] = d
        else:
            psi = local / data.radius
            xyz[rows] = data.points(psi)
            tangent[rows] = data.tangents(psi)
            kappa[rows] = 1.0 / data.radius
    return Centreline(s, xyz, tangent, kappa, np.zeros(len(s)), radii)


# --- the router ----------------------------------------------------------------------------


@dataclass(frozen=True)
class SearchRoute:
    """The route kept, its metrics and the search's bookkeeping."""

    centreline: Centreline
    polyline: np.ndarray  # (k, 3) corners of the kept shortcut polyline, ports included
    metrics: dict[str, Any]


def _lattice(field: Any, lo: np.ndarray, hi: np.ndarray, step: float, radius: float
             ) -> np.ndarray:  # fmt: skip
    """Field distances at the lattice nodes; exact only up to what the edge test of
    :func:`_astar` can tell apart (the radius plus the longest edge)."""
    shape = np.floor((hi - lo) / step + 1e-9).astype(np.int64) + 1
    axes = [lo[a] + step * np.arange(shape[a]) for a in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    return np.asarray(distance_below(field, grid, radius + step * np.sqrt(3.0)), np.float64)


def _links(
    point: np.ndarray, dist: np.ndarray, lo: np.ndarray, step: float, field: Any,
    radius: float, spacing: float,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Free lattice nodes within two steps of ``point`` with a free straight link to it:
    (flat indices, link lengths)."""
    shape = np.array(dist.shape)
    centre = np.round((point - lo) / step).astype(np.int64)
    rng = np.arange(-2, 3)
    ijk = np.stack(np.meshgrid(rng, rng, rng, indexing="ij"), -1).reshape(-1, 3) + centre
    ijk = ijk[np.all((ijk >= 0) & (ijk < shape), axis=1)]
    ijk = ijk[dist[ijk[:, 0], ijk[:, 1], ijk[:, 2]] >= radius]
    nodes = lo + ijk * step
    if len(ijk):
        ok = segments_free(np.repeat(point[None], len(nodes), 0), nodes, field, radius, spacing)
        ijk, nodes = ijk[ok], nodes[ok]
    flat = np.ravel_multi_index(ijk.T, dist.shape) if len(ijk) else np.zeros(0, np.int64)
    return flat.astype(np.int64), np.linalg.norm(nodes - point, axis=1)


def lattice_route(
    task: RoutingTask, field: Any, a: np.ndarray, b: np.ndarray, step: float,
    spacing: float,
) -> tuple[np.ndarray, int]:  # fmt: skip
    """A* waypoints (k, 3) from stub end ``a`` to stub end ``b`` (both included) and the
    number of expanded nodes; FproError when the lattice has no route."""
    lo, hi, radius = task.bounds_lo, task.bounds_hi, task.collision_radius
    dist = _lattice(field, lo, hi, step, radius)
    src, src_cost = _links(a, dist, lo, step, field, radius, spacing)
    dst, _ = _links(b, dist, lo, step, field, radius, spacing)
    if not len(src) or not len(dst):
        end = "start" if not len(src) else "target"
        raise FproError(f"{task.name}: no free {step:g} mm lattice node next to the {end} stub")
    goal_cost = np.full(dist.size, np.inf)
    goal_cost[dst] = np.linalg.norm(lo + np.stack(np.unravel_index(dst, dist.shape), -1) * step
                                    - b, axis=1)  # fmt: skip
    goal, parent, expanded = _astar(dist, radius, step, b, lo, src, src_cost, goal_cost)
    if goal < 0:
        raise FproError(f"{task.name}: no collision-free route on the {step:g} mm lattice")
    chain = [goal]
    while parent[chain[-1]] >= 0:
        chain.append(int(parent[chain[-1]]))
    ijk = np.stack(np.unravel_index(np.array(chain[::-1]), dist.shape), -1)
    return np.vstack([a, lo + ijk * step, b]), int(expanded)


def _candidates(
    task: RoutingTask, field: Any, inner: np.ndarray, r_fillet: float, config: SearchConfig
) -> list[SearchRoute]:
    """One filleted route per shortcut margin for the lattice route ``inner``."""
    radius, spacing, s_ref = task.collision_radius, config.check_spacing_mm, EnvConfig().s_max_mm
    routes = []
    for margin in config.shortcut_margins_mm:
        corners = shortcut(inner, field, radius + margin, spacing)
        polyline = np.vstack([task.start_position, corners, task.target_position])
        line = fillet_polyline(polyline, field, radius, r_fillet, config)
        metrics = centreline_metrics(line.s, line.xyz, line.tangent, line.kappa, line.tau,
                                     task, field, s_ref)  # fmt: skip
        bent = line.radii > 0
        metrics.update(
            margin_mm=margin,
            polyline_mm=float(np.linalg.norm(np.diff(polyline, axis=0), axis=1).sum()),
            corners=int(bent.sum()),
            corners_at_r_min=int((line.radii[bent] >= r_fillet * (1 - 1e-9)).sum()),
            min_fillet_mm=float(line.radii[bent].min()) if bent.any() else None,
        )
        routes.append(SearchRoute(line, polyline, metrics))
    return routes


def _rank_length(route: SearchRoute) -> tuple[bool, float, float]:
    m = route.metrics
    return (not m["cfi"], m["pl_mm"], m["mvr_percent"])


def _rank_manufacturable(route: SearchRoute) -> tuple[bool, float, float]:
    m = route.metrics
    return (not m["cfi"], m["mvr_percent"], m["pl_mm"])


def route_search(
    scene: Any, pipe: str, config: SearchConfig | None = None, *, field: Any = None
) -> SearchRoute:
    """The search reference route of task ``pipe`` (module docstring)."""
    config = config if config is not None else SearchConfig()
    return route_search_all(scene, pipe, config, field=field)[config.prefer]


def route_search_all(
    scene: Any, pipe: str, config: SearchConfig | None = None, *, field: Any = None
) -> dict[str, SearchRoute]:
    """The kept route of each preference (``"length"``, ``"manufacturable"``) from one
    search; the two may be the same route."""
    config = config if config is not None else SearchConfig()
    if isinstance(scene, str | Path):
        scene = load_scene(scene)
    field = load_field(scene) if field is None else field
    task = RoutingTask.from_scene(scene, pipe)
    if config.widen_mm > 0.0:
        task = replace(task, clearance=task.clearance + config.widen_mm)
    radius, spacing = task.collision_radius, config.check_spacing_mm
    start, target = task.start_position, task.target_position
    r_fillet = config.fillet_radius_mm or task.limits.R_min_mm
    stubs = sorted(config.stubs_mm)
    ends = [(start + stub * task.start_frame[0], target - stub * task.target_tangent)
            for stub in stubs]  # fmt: skip
    clear = segments_free(np.array([start] * len(stubs) + [target] * len(stubs)),
                          np.array([a for a, _ in ends] + [b for _, b in ends]),
                          field, radius, spacing)  # fmt: skip
    usable = [i for i in range(len(stubs)) if clear[i] and clear[len(stubs) + i]] or [0]

    routes: list[SearchRoute] = []
    expanded, step, failure = 0, config.lattice_mm, None
    for attempt in range(2 if config.refine_on_failure else 1):
        for i in usable:
            try:
                inner, n = lattice_route(task, field, *ends[i], step, spacing)
            except FproError as exc:
                failure = exc
                continue
            expanded += n
            for route in _candidates(task, field, inner, r_fillet, config):
                route.metrics["stub_mm"] = stubs[i]
                routes.append(route)
        if routes or attempt == 1:
            break
        step *= 0.5
    if not routes:
        assert failure is not None
        raise failure
    by_length = min(routes, key=_rank_length)
    by_mvr = min(routes, key=_rank_manufacturable)
    summary = dict(
        lattice_mm=step, expanded_nodes=expanded, candidates=len(routes),
        shortest_pl_mm=by_length.metrics["pl_mm"],
        shortest_mvr_percent=by_length.metrics["mvr_percent"],
        manufacturable_pl_mm=by_mvr.metrics["pl_mm"],
        manufacturable_mvr_percent=by_mvr.metrics["mvr_percent"],
    )  # fmt: skip
    for route in (by_length, by_mvr):
        route.metrics.update(summary)
    return {"length": by_length, "manufacturable": by_mvr}
