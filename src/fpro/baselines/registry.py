"""Method registry: every comparison method is a ``MethodFn`` registered by name.

A method takes ``(scene, pipe_name, seed, steps, out_dir)`` and returns a
``MethodResult`` with the raw route's metrics and, for Frenet-based methods, the metrics
after ``fpro.refine.close_task``. ``fpro bench`` runs every registered method the same way.
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fpro.errors import FproError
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



def lazy(module: str, attr: str) -> MethodFn:
    """A ``MethodFn`` that imports ``module.attr`` when first called: importing the registry
    stays cheap and free of import cycles (method modules import ``MethodResult`` from here)."""

    def run(scene: Scene, pipe: str, seed: int, steps: int, out_dir: Path) -> MethodResult:
        method = getattr(importlib.import_module(module), attr)
        return method(scene, pipe, seed, steps, out_dir)

    run.__qualname__ = run.__name__ = f"{module}.{attr}"
    return run


def _present(module: str) -> bool:
    """Whether ``module`` can be imported (its parent packages are imported to find it)."""
    try:
        return importlib.util.find_spec(module) is not None
    except ModuleNotFoundError:
        return False


#: (name in the paper's tables, module, attribute) of every method.
_ENTRIES = (
    ("fpro", "fpro.bench.frenet", "fpro"),
    ("fpro-n", "fpro.bench.frenet", "fpro_n"),
    ("fpro-r", "fpro.bench.frenet", "fpro_r"),
    ("sac", "fpro.baselines.sb3_methods", "sac"),
    ("td3", "fpro.baselines.sb3_methods", "td3"),
    ("ppg", "fpro.baselines.ppg", "ppg"),
    ("slpr", "fpro.baselines.cartesian.methods", "run_slpr"),
    ("m-slpr", "fpro.baselines.cartesian.methods", "run_m_slpr"),
    ("search", "fpro.baselines.search", "run_search"),
)

#: Every registered method by its name in the paper's tables; a method whose module is not
#: installed is left out (``fpro bench`` reports it as not available).
METHODS: dict[str, MethodFn] = {
    name: lazy(module, attr) for name, module, attr in _ENTRIES if _present(module)
}


def get_method(name: str) -> MethodFn:
    """The registered method ``name``; a one-line ``FproError`` listing the known ones."""
    try:
        return METHODS[name]
    except KeyError:
        known = ", ".join(sorted(METHODS)) or "none"
        raise FproError(f"unknown method {name!r} (registered: {known})") from None
