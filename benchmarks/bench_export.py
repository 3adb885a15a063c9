"""CAD export figures: STEP round-trip error of delivered pipes and their bend tables.

Each pipe is written as one STEP B-spline, read back with OpenCASCADE and compared with
its κ/τ reconstruction (symmetric point-to-polyline distance, 0.05 mm samples); its bend
table (LRA) is built and its stated approximation error printed. The pipes are the
stored collision-free routes of aeroengine Pipe-1..8 (tests/scene/aeroengine_routes.json),
or with ``--delivered DIR`` every DIR/<pipe>/path.json written by ``fpro route --out DIR``.

    NUMBA_NUM_THREADS=1 .venv/bin/python benchmarks/bench_export.py [--delivered DIR]
"""

from __future__ import annotations

import argparse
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


def _stored_routes() -> list[PipePath]:
    scene = load_scene("aeroengine")
    routes = json.loads(ROUTES.read_text(encoding="utf-8"))
    paths = []
    for name, r in routes.items():
        task = scene.tasks[name]
        paths.append(PipePath(np.array(r["s"]), np.array(r["kappa"]), np.array(r["tau"]),
                              StartPose.from_frame(task.start.position, r["frame"]),
                              task.diameter, name))  # fmt: skip
    return paths


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--delivered", type=Path, help="output folder of `fpro route`")
    args = parser.parse_args()
    if args.delivered is None:
        paths = _stored_routes()
    else:
        paths = [PipePath.load(f) for f in sorted(args.delivered.glob("*/path.json"))]
        if not paths:
            raise SystemExit(f"{args.delivered}: no <pipe>/path.json")
    print(f"machine: {os.cpu_count()} cores; command: "
          "NUMBA_NUM_THREADS=1 .venv/bin/python benchmarks/bench_export.py"
          + (f" --delivered {args.delivered}" if args.delivered else ""))
    print("| pipe | length mm | B-spline poles | STEP round trip mm | write s | LRA bends | "
          "free-form | LRA error mm |")
    print("|---|---|---|---|---|---|---|---|")
    worst = 0.0
    with tempfile.TemporaryDirectory() as folder:
        for path in paths:
            name = path.name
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
