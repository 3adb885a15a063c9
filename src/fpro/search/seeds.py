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
#: Extra clearance of the wide-corridor search seeds, mm, tried in turn while nothing
#: closes: a lattice route hugs the obstacles, where a pipe bent within R_min does not fit
#: (docs/routing.md; 30 mm closed both engine3 pipes round the casing).
WIDE_SEARCH_MM = (30.0, 60.0)


@dataclass(frozen=True)
class ClosedSeed:
    """A seed closed on its port: the closure and the seed's figures."""

    closure: Any  # fpro.refine.ClosureResult
    seed: dict[str, Any]

    def key(self) -> tuple[bool, float]:
        """Closed collision-free first, then the shorter pipe; else the nearer miss."""
        c = self.closure
        if c.closed:
            return (False, c.path.length)
        return (True, c.end_position_error_mm + c.end_angle_error_deg)


def closed_search_seeds(scene: Any, pipe: str, field: Any, closure_config: Any,
                        widen_mm: float = 0.0, preferences: tuple[str, ...] = SEARCH_SEEDS
                        ) -> list[ClosedSeed]:  # fmt: skip
    """The search routes (one search, each of ``preferences``) fitted as kappa/tau nodes,
    then closed; a route kept by both preferences is fitted once. ``widen_mm`` searches a
    corridor that much wider than the tube (``SearchConfig.widen_mm``); the fit and the
    closure are the real tube's. FproError when the lattice has no route."""
    from fpro.geometry.fit import fit_centreline
    from fpro.refine import close_task

    task = scene.tasks[pipe]
    limits, machine = scene.manufacturing.limits, scene.manufacturing.machine
    tick = time.perf_counter()
    routes = route_search_all(scene, pipe, SearchConfig(widen_mm=widen_mm), field=field)
    search_wall = time.perf_counter() - tick
    seeds: list[ClosedSeed] = []
    fitted: list[Any] = []
    for prefer in preferences:
        route = routes[prefer]
        if any(route is other for other in fitted):
            continue
        fitted.append(route)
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
        closure = close_task(fit.path, task, field, limits, config=closure_config,
                             machine=machine)  # fmt: skip
        name = "search" if prefer == "length" else f"search-{prefer[:5]}"
        seeds.append(ClosedSeed(closure, {
            "seed": f"{name}-wide" if widen_mm > 0.0 else name,
            "seed_pl_mm": fit.path.length,
            "search_pl_mm": route.metrics["shortest_pl_mm"],
            "fit_max_error_mm": fit.max_error_mm,
            "fit_rms_error_mm": fit.rms_error_mm,
            "seed_wall_s": search_wall + time.perf_counter() - tick,
        }))  # fmt: skip
    return seeds


def shorten_seed(closure: Any, scene: Any, pipe: str, field: Any, closure_config: Any) -> Any:
    """The closed pipe shortened by whole-route optimisation (``fpro.refine``)."""
    from fpro.refine import shorten_closed

    return shorten_closed(closure, scene.tasks[pipe], field, scene.manufacturing.limits,
                          config=closure_config, machine=scene.manufacturing.machine)


def reference_route(scene: Any, pipe: str, field: Any, closure_config: Any = None) -> Any:
    """The shortest closed, collision-free search pipe of task ``pipe`` (a ``PipePath``):
    every search seed closed, then shortened where the shortened pipe stays closed; where
    none closes, the same for the wide-corridor searches of ``WIDE_SEARCH_MM`` in turn.
    FproError when none closes."""
    from fpro.refine import ClosureConfig

    config = closure_config if closure_config is not None else ClosureConfig()
    done = []
    for widen in (0.0, *WIDE_SEARCH_MM):  # a wider corridor only when nothing closed
        try:
            seeds = closed_search_seeds(scene, pipe, field, config, widen_mm=widen)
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
