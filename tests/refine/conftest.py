"""Known exact pipes, analytic fields and an independent checker for the closure tests."""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
import pytest

from fpro.geometry.path import PipePath, StartPose
from fpro.manufacturing.feasible import eq11_ok, eq20_ok
from fpro.manufacturing.params import BendLimits

LIMITS = BendLimits()  # the paper's: R_min = 100 mm, kappa in [0, 0.01], |tau| <= 0.005
RADIUS = 15.0  # collision radius: 25 mm pipe / 2 + 2.5 mm clearance


class OpenSpace:
    """No obstacle anywhere (distance 1 m)."""

    def distance(self, points: np.ndarray) -> np.ndarray:
        return np.full(len(points), 1000.0)


class Wall:
    """An infinite slab z in [lo, hi] between start and target: every route collides."""

    def __init__(self, lo: float, hi: float) -> None:
        self.lo, self.hi = lo, hi

    def distance(self, points: np.ndarray) -> np.ndarray:
        z = points[:, 2]
        return np.maximum(self.lo - z, z - self.hi)


class Corridor:
    """Free space is a cylinder of radius ``r`` around the z axis (outside is solid)."""

    def __init__(self, r: float) -> None:
        self.r = r

    def distance(self, points: np.ndarray) -> np.ndarray:
        return self.r - np.hypot(points[:, 0], points[:, 1])


class Ball:
    """One solid sphere."""

    def __init__(self, centre: np.ndarray, r: float) -> None:
        self.centre, self.r = np.asarray(centre, dtype=float), r

    def distance(self, points: np.ndarray) -> np.ndarray:
        return np.linalg.norm(points - self.centre, axis=1) - self.r


START = StartPose(np.zeros(3), np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]))


def known_pipe() -> PipePath:
    """A port-to-port pipe inside Eq. (19) with kappa = tau = 0 at both ends and a lead-out.

    Policy-like 20 mm node steps; a 3D curve (torsion of both signs).
    """
    s = np.array([0, 20, 40, 60, 80, 100, 120, 140, 160, 180, 200, 220, 240, 290.0])
    kappa = np.array([0, 0.002, 0.005, 0.007, 0.006, 0.004, 0.003, 0.005, 0.006, 0.004,
                      0.003, 0.002, 0, 0])
    tau = np.array([0, 0.001, 0.002, 0.001, -0.001, -0.002, -0.001, 0.0005, 0.002, 0.001,
                    -0.001, 0.001, 0, 0])
    return PipePath(s, kappa, tau, START, 25.0, "known")


@dataclass(frozen=True)
class Measured:
    """What a test measures itself on a result path (not taken from the result)."""

    position_error_mm: float
    angle_error_deg: float
    min_clearance_mm: float
    mvr_percent: float
    nodes_in_ranges: bool
    nodes_eq19: bool
    zero_ends: bool
    lead_out_straight: bool


def measure(path: PipePath, target: np.ndarray, tangent: np.ndarray, field: object,
            radius: float, spacing: float = 0.5) -> Measured:
    """Independent measurement on a sampling finer than the closure's own (1 mm)."""
    smp = path.sample(spacing)
    end_t = smp.tangent[-1]
    angle = math.degrees(math.acos(float(np.clip(end_t @ tangent, -1.0, 1.0))))
    clearance = float(np.min(field.distance(np.ascontiguousarray(smp.xyz)))) - radius
    mvr = 100.0 * float(np.mean(~eq11_ok(smp.kappa, smp.tau, LIMITS.R_min_mm)))
    s, kappa, tau = path.nodes
    zero_ends = all(kappa[i] == 0.0 and tau[i] == 0.0 for i in (0, -2, -1))
    on_lead = smp.s >= s[-2]
    lead = smp.xyz[on_lead]
    chord = (lead[-1] - lead[0]) / np.linalg.norm(lead[-1] - lead[0])
    off_line = np.linalg.norm(np.cross(lead - lead[0], chord), axis=1)
    straight = bool(np.all(smp.kappa[on_lead] == 0.0) and np.all(smp.tau[on_lead] == 0.0)
                    and off_line.max() < 1e-9)
    return Measured(
        position_error_mm=float(np.linalg.norm(smp.xyz[-1] - target)),
        angle_error_deg=angle,
        min_clearance_mm=clearance,
        mvr_percent=mvr,
        nodes_in_ranges=bool(np.all(eq20_ok(kappa, tau, LIMITS))),
        nodes_eq19=bool(np.all(eq11_ok(kappa, tau, LIMITS.R_min_mm))),  # Eq. 19 = Eq. 11
        zero_ends=zero_ends,
        lead_out_straight=straight,
    )


def route_from(pipe: PipePath, d_kappa: np.ndarray, d_tau: np.ndarray,
               d_s: np.ndarray | None = None, drop: int = 2) -> PipePath:
    """A policy-like route: ``pipe`` without its last ``drop`` nodes (end of curvature and
    lead-out), the last nodes' kappa, tau (and s) perturbed, kappa kept in [0, 0.01]."""
    s, kappa, tau = (np.array(a) for a in pipe.nodes)
    s, kappa, tau = s[:-drop], kappa[:-drop], tau[:-drop]
    n = len(d_kappa)
    kappa[-n:] = np.clip(kappa[-n:] + d_kappa, 0.0, 0.01)
    tau[-n:] = np.clip(tau[-n:] + d_tau, -0.005, 0.005)
    if d_s is not None:
        s[-n:] += np.cumsum(d_s)
    return PipePath(s, kappa, tau, pipe.start, pipe.diameter, pipe.name, pipe.theta)


@pytest.fixture
def kit() -> SimpleNamespace:
    """The helpers above for the tests (test modules cannot import this conftest)."""
    return SimpleNamespace(
        LIMITS=LIMITS, RADIUS=RADIUS, START=START, OpenSpace=OpenSpace, Wall=Wall,
        Corridor=Corridor, Ball=Ball, known_pipe=known_pipe, measure=measure,
        route_from=route_from)
