"""What one comparison method returns (``MethodResult``) and its signature (``MethodFn``),
apart from the registry (``fpro.methods.registry``) so that method modules and the registry
that loads them do not import each other."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fpro.geometry.path import PipePath
from fpro.scene import Scene


@dataclass
class MethodResult:
    """One run of one method on one pipe task with one seed.

    ``metrics`` (raw route, before refinement): ``pl_mm``, ``cfi`` (bool, collision-free at
    the pipe radius on the whole route), ``mvr_percent`` (Eq. 11 at the samples),
    ``l_align``, ``end_position_error_mm``, ``end_angle_error_deg``, ``success``.
    ``refined`` (Frenet methods only, after ``fpro.refine.close_task``): ``pl_mm``,
    ``closed``, end errors, ``collision_free``, ``mvr_percent``.
    """

    method: str
    pipe: str
    seed: int
    steps: int
    wall_s: float
    path: PipePath | None  # raw route as a PipePath (Frenet methods); Cartesian methods: None
    xyz: np.ndarray | None  # (n, 3) centre line samples at 1 mm spacing, for figures
    s: np.ndarray  # arc length samples (mm), 1 mm spacing as FPRO's metrics
    kappa: np.ndarray  # curvature at s (1/mm)
    tau: np.ndarray  # torsion at s (1/mm)
    metrics: dict
    refined: dict | None
    progress_csv: Path | None  # learning curve (columns steps, mean_return at least)


MethodFn = Callable[[Scene, str, int, int, Path], MethodResult]
