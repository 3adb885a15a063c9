"""The lattice search reference as a compared method (``fpro.search``: A*, string pulling,
R_min fillets; no learning)."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

from fpro.io import atomic_write_json
from fpro.methods.result import MethodResult
from fpro.search import route_search

ROUTE_FILE = "route.json"


def run_search(scene: Any, pipe: str, seed: int, steps: int, out_dir: Path) -> MethodResult:
    """The search reference as a ``MethodFn``: deterministic, no learning (``seed`` and
    ``steps`` are not used; ``steps`` is reported as 0). Writes ``out_dir/route.json``."""
    tick = time.perf_counter()
    route = route_search(scene, pipe)
    line = route.centreline
    wall = time.perf_counter() - tick
    out = Path(out_dir)
    atomic_write_json(out / ROUTE_FILE, {
        "method": "search", "pipe": pipe, "polyline_mm": route.polyline.tolist(),
        "fillet_radii_mm": line.radii.tolist(),
        "metrics": {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                    for k, v in route.metrics.items()},
    })  # fmt: skip
    return MethodResult(
        method="search", pipe=pipe, seed=int(seed), steps=0, wall_s=wall, path=None,
        xyz=line.xyz, s=line.s, kappa=line.kappa, tau=line.tau, metrics=route.metrics,
        refined=None, progress_csv=None,
    )  # fmt: skip
