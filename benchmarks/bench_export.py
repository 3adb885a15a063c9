"""CAD export figures: STEP round-trip error of the aeroengine pipes and their bend tables.

Each of the stored collision-free routes of Pipe-1..8 (tests/scene/aeroengine_routes.json)
is written as one STEP B-spline, read back with OpenCASCADE and compared with its κ/τ
reconstruction (symmetric point-to-polyline distance, 0.05 mm samples); its bend table
(LRA) is built and its stated approximation error printed.

    NUMBA_NUM_THREADS=1 .venv/bin/python benchmarks/bench_export.py
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from fpro.cad import occ
from fpro.cad.curve import MEASURE_SPACING_MM, curve_distance
from fpro.cad.export import export
from fpro.cad.lra import bend_table
from fpro.geometry.path import PipePath, StartPose
from fpro.scene import load_scene

ROUTES = Path(__file__).parents[1] / "tests" / "scene" / "aeroengine_routes.json"


def main() -> None:
    scene = load_scene("aeroengine")
    routes = json.loads(ROUTES.read_text(encoding="utf-8"))
    print(f"machine: {os.cpu_count()} cores; command: "
          "NUMBA_NUM_THREADS=1 .venv/bin/python benchmarks/bench_export.py")
    print("| pipe | length mm | B-spline poles | STEP round trip mm | write s | LRA bends | "
          "free-form | LRA error mm |")
    print("|---|---|---|---|---|---|---|---|")
    worst = 0.0
    with tempfile.TemporaryDirectory() as folder:
        for name, r in routes.items():
            task = scene.tasks[name]
            path = PipePath(np.array(r["s"]), np.array(r["kappa"]), np.array(r["tau"]),
                            StartPose.from_frame(task.start.position, r["frame"]),
                            task.diameter, name)  # fmt: skip
            file = Path(folder) / f"{name}.step"
            t0 = time.perf_counter()
            result = export([path], "step", file)
            seconds = time.perf_counter() - t0
            (_, shape), = occ.read_named_shapes(file)
            (pts,) = occ.curve_points(shape, MEASURE_SPACING_MM)
            error = curve_distance(pts, path.resample(MEASURE_SPACING_MM).xyz)
            worst = max(worst, error)
            poles = result.notes[0].split(", ")[1].split()[0]
            table = bend_table(path)
            print(f"| {name} | {path.length:.1f} | {poles} | {error:.2e} | {seconds:.2f} | "
                  f"{len(table.bends)} | {len(table.free_form)} | {table.error_mm:.1f} |")
    print(f"worst STEP round trip: {worst:.2e} mm")


if __name__ == "__main__":
    main()
