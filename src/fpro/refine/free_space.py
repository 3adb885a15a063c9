"""The shortest manufacturable pipe between two ports with no obstacles: a reference length.

Obstacles only lengthen a pipe, so the shortest κ/τ pipe (Eq. 12, 19; the die bound with a
machine) that meets both ports in free space bounds every delivered pipe of the task from
below. It is found by multi-start: random node sets are closed on the port
(:func:`fpro.refine.close_route` in an empty scene) and shortened by the constrained
program of :mod:`fpro.refine.shorten`; the shortest result is reported. A heuristic global
optimum (the starts are random), not a proof: docs/routing.md reports how the starts agree.

A lattice search's lines and fillets are no such bound: they turn their bending plane on
straights and bend tighter than R_min, which a κ/τ pipe of Eq. (19) cannot do.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fpro.blas import single_threaded_blas
from fpro.geometry.path import PipePath, StartPose
from fpro.manufacturing.feasible import NodeLimits
from fpro.manufacturing.params import BendLimits, MachineParams
from fpro.refine.closure import close_route, shorten_route
from fpro.refine.config import ClosureConfig

FloatArray = NDArray[np.float64]

#: Distance reported by the empty scene, mm: beyond any pipe radius.
_FAR_MM = 1.0e6


class EmptyField:
    """A collision field with no obstacles (every point far from everything)."""

    def distance(self, points: FloatArray) -> FloatArray:
        return np.full(len(points), _FAR_MM)


@dataclass(frozen=True)
class FreeSpaceStart:
    """One start that closed in free space: its pipe as closed and as shortened."""

    closed: PipePath  #: the start closed on the port, before shortening
    shortened: PipePath  #: the same pipe shortened


@dataclass(frozen=True)
class FreeSpaceResult:
    """The shortest free-space pipe found and every start that closed, shortest first."""

    path: PipePath | None  #: None when no start closed
    starts: tuple[FreeSpaceStart, ...] = ()  #: ordered by shortened length

    @property
    def lengths_mm(self) -> tuple[float, ...]:
        """Shortened length of every start that closed, ascending."""
        return tuple(one.shortened.length for one in self.starts)

    @property
    def length_mm(self) -> float:
        return float("nan") if self.path is None else self.path.length


@single_threaded_blas
def shortest_free_space(
    start_position: FloatArray,
    start_direction: FloatArray,
    target_position: FloatArray,
    target_direction_out: FloatArray,
    diameter: float,
    limits: BendLimits,
    *,
    machine: MachineParams | None,
    starts: int = 8,
    nodes: int = 12,
    seed: int = 0,
    config: ClosureConfig | None = None,
) -> FreeSpaceResult:
    """Multi-start search of the shortest pipe from ``start`` into the target port with no
    obstacles (module docstring): ``starts`` random sets of ``nodes`` nodes (κ, τ inside
    Eq. 19, spread over 1.2 × the port distance + 2 R, random θ), each closed and shortened.
    ``machine`` is required: its die bound k·A0/R ≤ 1 joins Eq. (11) (pass the scene's
    ``scene.manufacturing.machine``); ``machine=None`` explicitly means no die bound (a path
    with no machine, e.g. geometry-only tests)."""
    start = StartPose.from_direction(start_position, start_direction)
    rng = np.random.default_rng(seed)
    node_limits = NodeLimits.from_limits(limits, machine)
    target = np.asarray(target_position, np.float64)
    span = 1.2 * float(np.linalg.norm(target - start.position)) + 2.0 * node_limits.radius_mm
    field = EmptyField()
    radius = 0.5 * diameter
    closed_starts: list[FreeSpaceStart] = []
    for k in range(starts):
        # every other start is gentle (|κ| ≤ 0.2 / R): near-straight routes that close
        # into short pipes, where strongly bent starts tend to stay in loops
        scale = 0.2 if k % 2 == 0 else 1.0
        kappa = scale * rng.uniform(node_limits.kappa_min, node_limits.kappa_max, nodes)
        tau = rng.uniform(-1.0, 1.0, nodes) * node_limits.tau_cap(kappa)
        if node_limits.reversal:  # no sign change with torsion: keep the start feasible
            tau[:] = 0.0
        kappa[0] = tau[0] = kappa[-1] = tau[-1] = 0.0
        path = PipePath(np.linspace(0.0, span, nodes), kappa, tau, start, diameter,
                        theta=float(rng.uniform(0.0, 2.0 * np.pi)))  # fmt: skip
        closed = close_route(path, target, target_direction_out, field, limits,
                             clearance_radius=radius, config=config, machine=machine)  # fmt: skip
        if not closed.closed:
            continue
        shortened = shorten_route(closed, target, target_direction_out, field, limits,
                                  clearance_radius=radius, config=config, machine=machine)
        closed_starts.append(FreeSpaceStart(closed.path, shortened.path))
    closed_starts.sort(key=lambda one: one.shortened.length)
    best = closed_starts[0].shortened if closed_starts else None
    return FreeSpaceResult(best, tuple(closed_starts))
