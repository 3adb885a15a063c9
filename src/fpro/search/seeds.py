"""Search routes as kappa/tau pipes: the lattice route fitted (``fpro.geometry.fit``),
closed on its port and shortened (``fpro.refine``). No training: the routes a user gets
for a new engine in seconds, and the reference route of the guided reward
(``fpro.env.shaping``)."""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np

from fpro.errors import FproError
from fpro.scene.field import distance_below
from fpro.search.lattice import SearchConfig, route_search_all

#: The search routes used as seeds: the shortest (often breaking Eq. 11 at tight
#: fillets, so the fitted pipe swings wide) and the most manufacturable (longer stubs and
#: R_min fillets, which a kappa/tau pipe follows closely).
SEARCH_SEEDS = ("length", "manufacturable")
#: Clearance margin the fitted search seed keeps beyond the tube radius, mm.
FIT_MARGIN_MM = 1.0
#: Extra clearance of the wide-corridor search seeds, mm, tried narrowest first while
#: nothing closes: a lattice route hugs the obstacles, where a pipe bent within R_min does
#: not fit (docs/routing.md; engine3's E3-7 closes at 15 and 20 mm and misses by 0.9° at
#: 30 mm on one machine, 30 mm closed it and E3-2 on another).
WIDE_SEARCH_MM = (15.0, 30.0, 60.0)


@dataclass(frozen=True)
class ClosedSeed:
    """A seed closed on its port: the closure and the seed's figures."""

    closure: Any  # fpro.refine.ClosureResult
    seed: dict[str, Any]

    def key(self) -> tuple[bool, float]:
        """Closed collision-free first, then the shorter pipe; else the nearer miss
        (:func:`miss_figure`)."""
        c = self.closure
        if c.closed:
            return (False, c.path.length)
        return (True, miss_figure(c))


def miss_figure(closure: Any) -> float:
    """How far a closure that failed is from delivered: end position error (mm) + end
    angle error (°) + how deep the tube cuts into an obstacle (mm), so a pipe on its port
    but through the casing is no near miss."""
    depth = max(0.0, -closure.min_clearance_mm)
    return closure.end_position_error_mm + closure.end_angle_error_deg + depth


@dataclass(frozen=True)
class FittedSeed:
    """A search route fitted as kappa/tau nodes, before its closure."""

    name: str  # the seed's name in reports: search, search-manuf, ...-wide
    route: Any  # fpro.search.SearchRoute
    fit: Any  # fpro.geometry.fit.FitResult
    wall_s: float  # the search's and the fit's time


def fitted_search_seeds(
    scene: Any, pipe: str, field: Any, widen_mm: float = 0.0,
    preferences: tuple[str, ...] = SEARCH_SEEDS,
) -> list[FittedSeed]:  # fmt: skip
    """The search routes (one search, each of ``preferences``) fitted as kappa/tau nodes;
    a route kept by both preferences is fitted once. ``widen_mm`` searches a corridor that
    much wider than the tube (``SearchConfig.widen_mm``); the fit is the real tube's.
    FproError when the lattice has no route."""
    from fpro.geometry.fit import fit_centreline

    task = scene.tasks[pipe]
    limits = scene.manufacturing.limits
    tick = time.perf_counter()
    routes = route_search_all(scene, pipe, SearchConfig(widen_mm=widen_mm), field=field)
    search_wall = time.perf_counter() - tick
    seeds: list[FittedSeed] = []
    for prefer in preferences:
        route = routes[prefer]
        if any(route is other.route for other in seeds):
            continue
        tick = time.perf_counter()
        fit = fit_centreline(
            route.centreline.xyz, r_min_mm=limits.R_min_mm, kappa_range=limits.signed_kappa_range,
            tau_range=limits.tau_range, torsion_ratio=limits.torsion_ratio_max,
            diameter=task.diameter,
            start_direction=task.start.direction,
            end_direction=-np.asarray(task.target.direction), name=pipe,
            distance=partial(distance_below, field, below=task.radius + FIT_MARGIN_MM),
            clearance_mm=task.radius + FIT_MARGIN_MM,
        )  # fmt: skip
        name = "search" if prefer == "length" else f"search-{prefer[:5]}"
        name = f"{name}-wide" if widen_mm > 0.0 else name
        seeds.append(FittedSeed(name, route, fit, search_wall + time.perf_counter() - tick))
    return seeds


def closed_search_seeds(scene: Any, pipe: str, field: Any, closure_config: Any,
                        widen_mm: float = 0.0, preferences: tuple[str, ...] = SEARCH_SEEDS,
                        fitted: list[FittedSeed] | None = None) -> list[ClosedSeed]:  # fmt: skip
    """The fitted search routes (:func:`fitted_search_seeds`, or ``fitted`` where given:
    the same search closed again with another closure setting), each closed on its port.
    FproError when the lattice has no route."""
    from fpro.refine import close_task

    task = scene.tasks[pipe]
    limits, machine = scene.manufacturing.limits, scene.manufacturing.machine
    if fitted is None:
        fitted = fitted_search_seeds(scene, pipe, field, widen_mm, preferences)
    seeds: list[ClosedSeed] = []
    for one in fitted:
        tick = time.perf_counter()
        closure = close_task(one.fit.path, task, field, limits, config=closure_config,
                             machine=machine)  # fmt: skip
        seeds.append(ClosedSeed(closure, {
            "seed": one.name,
            "seed_pl_mm": one.fit.path.length,
            "search_pl_mm": one.route.metrics["shortest_pl_mm"],
            "fit_max_error_mm": one.fit.max_error_mm,
            "fit_rms_error_mm": one.fit.rms_error_mm,
            "seed_wall_s": one.wall_s + time.perf_counter() - tick,
        }))  # fmt: skip
    return seeds


#: Random starts of the free-space seed (``fpro.refine.shortest_free_space``).
FREE_SPACE_STARTS = 6


def free_space_seed(scene: Any, pipe: str, field: Any, config: Any,
                    search_pl_mm: float | None = None) -> ClosedSeed | None:  # fmt: skip
    """The free-space pipes of task ``pipe`` closed among the obstacles: the seed of a task
    whose search seeds do not close (``fpro.route``). Every start that closed in free space
    is tried, shortest first, as shortened and then as first closed (the shortened pipe
    hugs the straight line through the obstacles, the unshortened one may pass them), up
    to the first that closes; else the nearest miss. The search's reference length goes
    into the report where there is one; None where no start closes even in free space."""
    from fpro.refine import close_task, shortest_free_space

    task, limits = scene.tasks[pipe], scene.manufacturing.limits
    tick = time.perf_counter()
    free = shortest_free_space(task.start.position, task.start.direction,
                               task.target.position, task.target.direction, task.diameter,
                               limits, machine=scene.manufacturing.machine,
                               starts=FREE_SPACE_STARTS, config=config)  # fmt: skip
    best: ClosedSeed | None = None
    tried = 0
    for rank, start in enumerate(free.starts):
        for form, path in (("shortened", start.shortened), ("closed", start.closed)):
            closure = close_task(path, task, field, limits, config=config,
                                 machine=scene.manufacturing.machine)  # fmt: skip
            tried += 1
            seed = {"seed": "free-space", "seed_pl_mm": path.length,
                    "free_space_rank": rank, "free_space_form": form}  # fmt: skip
            candidate = ClosedSeed(closure, seed)
            if best is None or candidate.key() < best.key():
                best = candidate
            if closure.closed:
                break
        if best is not None and best.closure.closed:
            break
    if best is None:
        return None
    best.seed.update({"free_space_tries": tried, "seed_wall_s": time.perf_counter() - tick})
    if search_pl_mm is not None:
        best.seed["search_pl_mm"] = search_pl_mm
    return best


def shorten_seed(closure: Any, scene: Any, pipe: str, field: Any, closure_config: Any) -> Any:
    """The closed pipe shortened by whole-route optimisation (``fpro.refine``)."""
    from fpro.refine import shorten_closed

    return shorten_closed(closure, scene.tasks[pipe], field, scene.manufacturing.limits,
                          config=closure_config, machine=scene.manufacturing.machine)


def reference_route(
    scene: Any, pipe: str, field: Any, closure_config: Any = None,
    fitted: dict[float, list[FittedSeed] | FproError] | None = None,
) -> Any:  # fmt: skip
    """The shortest closed, collision-free search pipe of task ``pipe`` (a ``PipePath``):
    every search seed closed, then shortened where the shortened pipe stays closed; where
    none closes, the same for the wide-corridor searches of ``WIDE_SEARCH_MM`` in turn.
    ``fitted`` (a dict, empty at first) keeps each corridor's fitted seeds (or the
    lattice's FproError) for a next call with another ``closure_config``: the search and
    the fit do not depend on it. FproError when none closes."""
    from fpro.refine import ClosureConfig

    config = closure_config if closure_config is not None else ClosureConfig()
    memo = fitted if fitted is not None else {}
    done = []
    for widen in (0.0, *WIDE_SEARCH_MM):  # a wider corridor only when nothing closed
        if widen not in memo:
            try:
                memo[widen] = fitted_search_seeds(scene, pipe, field, widen_mm=widen)
            except FproError as exc:
                memo[widen] = exc
        try:
            if isinstance(memo[widen], FproError):
                raise memo[widen]
            seeds = closed_search_seeds(scene, pipe, field, config, widen_mm=widen,
                                        fitted=memo[widen])  # fmt: skip
        except FproError:
            if widen == 0.0:
                raise
            continue  # no route in so wide a corridor
        for seed in seeds:
            if not seed.closure.closed:
                continue
            shortened = shorten_seed(seed.closure, scene, pipe, field, config)
            done.append(shortened if shortened.closed else seed.closure)  # keep it closed
        if done:
            break
    if not done:
        raise FproError(f"{pipe}: no search route closed on the port")
    return min(done, key=lambda c: c.path.length).path
