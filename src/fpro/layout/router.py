"""Route every pipe of a scene together (docs/layout.md).

Pipes are routed one at a time in :func:`fpro.layout.order.layout_order` (longest port
distance first) with :func:`fpro.route.route_pipe`. With ``alone_first`` a pipe is first
routed as if it were alone, against the scene's field, and that route is kept when it is
delivered and clears every delivered tube by the pair's ``pipe_clearance`` on the exact
tube geometry (where pipes do not meet, the layout costs no more than routing each pipe
by itself). Otherwise, and always without ``alone_first``, it is routed against a
:class:`LayoutField`: the scene's field plus every delivered tube, inflated by the pair's
``pipe_clearance`` (with ``gridded``, read from one grid: :class:`GriddedLayoutField`). A
delivered pipe joins the tube set (one tree, nothing rebuilt); a pipe that is not
delivered names its blockers, the delivered tubes that its failed route (or, with no route,
its port-to-port corridor) comes within ``blocker_margin_mm`` of their required gap, else
the nearest one; one that is not delivered alone either (or with no tube delivered yet)
has none, as the other pipes do not cause its failure. While the rip-up budget lasts,
those blockers are ripped up (their tubes removed), the failed pipe is routed first and
the ripped ones after it, a negotiation in the spirit of PathFinder's rip-up-and-reroute:
each rip-up is one event of the budget and a pipe is ripped at most ``ripups_per_pipe``
times. When the budget is spent, a failure is final and reports its blockers.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from fpro.errors import FproError, InputError
from fpro.layout.field import REACH_MM, GriddedLayoutField, LayoutField, LayoutScene
from fpro.layout.order import layout_order, pair_gap, pipe_clearances
from fpro.layout.tubes import Tube, TubeSet
from fpro.route import RoutedPipe, route_pipe
from fpro.scene import CollisionField


class LayoutConfig(BaseModel):
    """Settings of the negotiated layout (docs/layout.md)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    ripup_budget: int = Field(4, ge=0, description="rip-up events in all")
    ripups_per_pipe: int = Field(2, ge=0, description="times one pipe may be ripped up")
    blocker_margin_mm: float = Field(
        10.0, ge=0, description="a tube this close to a failed route's required gap blocks it")
    corridor_stub_mm: float = Field(
        100.0, gt=0, description="port stubs of the corridor of a pipe with no route")
    reach_mm: float = Field(REACH_MM, gt=0, description="the composite field is exact below")
    gridded: bool = Field(
        True, description="route against the composite field read from one grid "
                          "(GriddedLayoutField); the exact check still measures the tubes")
    alone_first: bool = Field(
        True, description="try each pipe's route as if alone first; keep it when it clears "
                          "the delivered pipes")


@dataclass(frozen=True)
class Attempt:
    """One call of the router for one pipe."""

    pipe: str
    delivered: bool
    message: str
    blocked_by: list[str]
    wall_s: float


@dataclass
class LayoutResult:
    """The layout: per pipe the last route (delivered or the nearest miss; None when no
    seed route existed), what was re-routed and why, what blocked each failure."""

    order: list[str]
    routed: dict[str, RoutedPipe | None]
    delivered: list[str]
    failures: dict[str, dict[str, Any]]
    rerouted: list[str]
    ripups: list[dict[str, Any]]
    attempts: list[Attempt]
    clearances: dict[str, float]
    wall_s: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)

    def paths(self) -> dict[str, Any]:
        """Every routed pipe's path (delivered first, in delivery order)."""
        names = self.delivered + [n for n in self.order if n not in self.delivered]
        return {n: self.routed[n].path for n in names if self.routed.get(n) is not None}  # type: ignore[union-attr]


def is_delivered(routed: RoutedPipe) -> bool:
    """Closed on its port and clear on the exact check (obstacles and tubes)."""
    return bool(routed.closure.closed and routed.metrics()["collision_free"])


def _failure_message(routed: RoutedPipe) -> str:
    """Why a routed pipe is not delivered: the closure's unmet requirements (its end on
    the port, clearance, bending limits), else the exact clearance it lacks."""
    if not routed.closure.closed:
        return routed.closure.message
    return f"not clear (exact clearance {routed.exact_clearance_mm:.2f} mm)"


class _Layout:
    """The state of one layout run: the tube set, the delivered pipes, the budget."""

    def __init__(self, scene: Any, field_: Any, config: LayoutConfig,
                 route: Callable[[Any, str, Any], RoutedPipe],
                 log: Callable[[str], None]) -> None:  # fmt: skip
        self.scene = LayoutScene.wrap(scene)
        self.base = field_
        self.config = config
        self.route = route
        self.log = log
        self.tubes = TubeSet()
        self.clearances = pipe_clearances(scene)

    def offsets(self, name: str) -> dict[str, float]:
        """r_i + g_i - c per delivered tube i for pipe ``name`` (``LayoutField``)."""
        task = self.scene.tasks[name]
        return {t.name: t.radius + pair_gap(self.clearances, t.name, name) - task.clearance
                for t in self.tubes if t.name != name}  # fmt: skip

    def field_for(self, name: str) -> LayoutField:
        offsets, reach = self.offsets(name), self.config.reach_mm
        if self.config.gridded and isinstance(self.base, CollisionField):
            return GriddedLayoutField(self.base, self.tubes, offsets, reach)
        return LayoutField(self.base, self.tubes, offsets, reach)

    def corridor(self, name: str) -> np.ndarray:
        """Port, stub end, stub end, port of ``name``, sampled every mm."""
        task, stub = self.scene.tasks[name], self.config.corridor_stub_mm
        corners = np.array([task.start.position, task.start.position + stub * task.start.direction,
                            task.target.position + stub * task.target.direction,
                            task.target.position])  # fmt: skip
        pieces = [np.linspace(a, b, max(2, int(np.linalg.norm(b - a)) + 1))
                  for a, b in itertools.pairwise(corners)]  # fmt: skip
        return np.vstack(pieces)

    def blockers(self, name: str, routed: RoutedPipe | None) -> tuple[list[str], dict[str, float]]:
        """The delivered tubes that block ``name`` (module docstring) and each tube's
        clearance beyond the required gap to the failed route (or corridor), mm."""
        task = self.scene.tasks[name]
        points = routed.path.sample(1.0).xyz if routed is not None else self.corridor(name)
        offsets = self.offsets(name)
        margin = {t.name: float(t.axis_distance(points).min()) - offsets[t.name] - task.radius
                  for t in self.tubes if t.name in offsets}  # fmt: skip
        near = sorted((n for n, c in margin.items() if c < self.config.blocker_margin_mm),
                      key=margin.__getitem__)  # fmt: skip
        if not near and margin:
            near = [min(margin, key=margin.__getitem__)]
        return near, margin

    def tube_clearance(self, name: str, routed: RoutedPipe) -> float:
        """The smallest surface gap of ``routed`` to a delivered tube beyond the gap the pair
        requires (exact tube geometry, samples every mm; ``inf`` with no tubes)."""
        points = routed.path.sample(1.0).xyz
        exact = LayoutField(self.base, self.tubes, self.offsets(name), self.config.reach_mm)
        gaps = exact.tube_distance(points)
        return float(gaps.min(initial=np.inf)) - self.scene.tasks[name].radius

    def attempt(self, name: str) -> tuple[RoutedPipe | None, str, float, bool]:
        """Route ``name`` against the current tubes: (result or None, failure message, s,
        whether it failed alone too). A pipe not delivered alone, against the scene's field
        only, is not routed among the tubes: they add obstacles, so no rip-up can help it."""
        tick = time.perf_counter()
        alone_only = not len(self.tubes)
        try:
            if self.config.alone_first and len(self.tubes):
                alone = self.route(self.scene, name, self.base)
                if not is_delivered(alone):
                    return alone, _failure_message(alone), time.perf_counter() - tick, True
                if self.tube_clearance(name, alone) >= 0.0:
                    self.log(f"{name}: its route alone clears the delivered pipes")
                    return alone, "", time.perf_counter() - tick, False
            routed: RoutedPipe | None = self.route(self.scene, name, self.field_for(name))
        except InputError:
            raise
        except FproError as exc:  # no seed route: the lattice found no corridor
            return None, str(exc), time.perf_counter() - tick, alone_only
        assert routed is not None
        message = "" if is_delivered(routed) else _failure_message(routed)
        return routed, message, time.perf_counter() - tick, alone_only

    def run(self, names: list[str]) -> LayoutResult:
        order = layout_order(self.scene, names)
        routed: dict[str, RoutedPipe | None] = {}
        delivered: list[str] = []
        failures: dict[str, dict[str, Any]] = {}
        rerouted: list[str] = []
        ripups: list[dict[str, Any]] = []
        attempts: list[Attempt] = []
        ripped = dict.fromkeys(order, 0)
        budget = self.config.ripup_budget
        queue = list(order)
        start = time.perf_counter()
        while queue:
            name = queue.pop(0)
            self.log(f"routing {name} against {len(self.tubes)} delivered pipe(s) ...")
            result, message, wall, alone = self.attempt(name)
            routed[name] = result
            if result is not None and not message:
                self.tubes.add(Tube.from_path(name, result.path))
                delivered.append(name)
                failures.pop(name, None)
                attempts.append(Attempt(name, True, "", [], wall))
                continue
            blocked_by, margins = ([], {}) if alone else self.blockers(name, result)
            attempts.append(Attempt(name, False, message, blocked_by, wall))
            free = [b for b in blocked_by if ripped[b] < self.config.ripups_per_pipe]
            if budget > 0 and free:
                budget -= 1
                for b in free:
                    self.tubes.remove(b)
                    delivered.remove(b)
                    ripped[b] += 1
                    if b not in rerouted:
                        rerouted.append(b)
                ripups.append({"failed": name, "message": message, "ripped": free})
                self.log(f"{name}: {message}; ripped up {', '.join(free)}")
                queue = [name, *free, *queue]
                continue
            failures[name] = {
                "message": message, "blocked_by": blocked_by,
                "clearance_beyond_gap_mm": {b: margins[b] for b in blocked_by},
            }  # fmt: skip
        return LayoutResult(order, routed, delivered, failures, rerouted, ripups, attempts,
                            self.clearances, time.perf_counter() - start)


def route_layout(scene: Any, names: list[str], field_: Any, *,
                 policy_files: dict[str, Path | None] | None = None, method: str = "auto",
                 config: LayoutConfig | None = None, log: Callable[[str], None] | None = None,
                 **route_options: Any) -> LayoutResult:  # fmt: skip
    """Route the tasks ``names`` of ``scene`` together (module docstring) against the
    scene's collision field ``field_``; ``route_options`` go to
    :func:`fpro.route.route_pipe` (samples, seed, closure_config, force_policy)."""
    unknown = [n for n in names if n not in scene.tasks]
    if unknown:
        raise InputError(f"is not a task of scene {scene.name!r} (tasks: "
                         f"{', '.join(scene.tasks)})", field="--pipe", value=unknown[0])
    files = policy_files or {}

    def route(layout_scene: Any, name: str, layout_field: Any) -> RoutedPipe:
        return route_pipe(layout_scene, name, files.get(name), layout_field, method=method,
                          **route_options)

    layout = _Layout(scene, field_, config or LayoutConfig(), route, log or (lambda _: None))
    return layout.run(list(names))
