"""Validation time for a 500,000-point scan of a 1 m pipe (target: under 10 s on 2 cores).

Simulates a hard scan (0.2 mm noise, 30 % occluded, 1 % outliers, random rigid
transform, springback 0.93) of a 1 m, 25 mm pipe, writes it as binary PLY, then times what
``fpro validate`` does: read the PLY, validate (axis extraction, springback fit,
registration, metrics), render and write the outputs. The first run includes numba's
compile or cache load; the figures are the best of the warm runs. Prints the machine and
the command.

With ``--accuracy N`` it also prints the accuracy over N seeds of the same hard scan at
40,000 and 80,000 points (springback 0.92 / 0.95): RMS distance of the extracted axis to
the true axis, the worst end gap, the radius error and the springback estimate's error.

Run: .venv/bin/python benchmarks/bench_validate.py [--points 500000] [--repeats 3]
     [--accuracy 8]
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from fpro.geometry.path import PipePath, StartPose
from fpro.validate.axis import extract_axis
from fpro.validate.cloud import load_cloud, write_cloud
from fpro.validate.pipeline import validate_scan
from fpro.validate.polyline import Polyline
from fpro.validate.report import write_results
from fpro.validate.scan import ScanSimConfig, simulate_design
from fpro.validate.springback import estimate_springback

HARD = {"noise_mm": 0.2, "occlusion_fraction": 0.3, "outlier_fraction": 0.01}


def design() -> PipePath:
    """The 1 m test pipe of tests/validate (kappa <= 0.009, |tau| <= 0.004 per mm)."""
    return PipePath(
        nodes_s=np.linspace(0.0, 1000.0, 7),
        nodes_kappa=[0.0, 0.008, 0.001, 0.007, 0.0, 0.009, 0.0],
        nodes_tau=[0.0, 0.003, -0.002, 0.0, 0.004, -0.003, 0.0],
        start=StartPose(np.zeros(3), np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])),
        diameter=25.0,
    )


def accuracy(seeds: int) -> None:
    """Extraction and springback accuracy on hard scans with known truth."""
    path = design()
    rows = []
    for seed in range(seeds):
        for n in (40_000, 80_000):
            cfg = ScanSimConfig(n_points=n, kappa_factor=0.92, tau_factor=0.95, seed=seed, **HARD)
            sim = simulate_design(path, cfg)
            axis = extract_axis(sim.points, 12.5)
            xyz = axis.xyz
            if np.linalg.norm(xyz[0] - sim.axis_xyz[0]) > np.linalg.norm(xyz[0] - sim.axis_xyz[-1]):
                xyz = xyz[::-1]
            d = Polyline(sim.axis_xyz).closest(xyz).distance
            ends = np.linalg.norm(xyz[[0, -1]] - sim.axis_xyz[[0, -1]], axis=1).max()
            sb = estimate_springback(path, axis.xyz)
            rms = float(np.sqrt(np.mean(d**2)))
            rows.append((rms, ends, abs(axis.radius - 12.5), abs(sb.kappa_scale / 0.92 - 1)))
    a = np.array(rows)
    print(f"accuracy over {len(a)} hard scans (seeds 0..{seeds - 1} x 40k/80k points):")
    for k, name in enumerate(["axis RMS (mm)", "worst end gap (mm)", "radius error (mm)",
                              "springback error (rel)"]):  # fmt: skip
        print(f"  {name:<24} median {np.median(a[:, k]):.4f}  max {a[:, k].max():.4f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=500_000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--accuracy", type=int, default=0, help="seeds of the accuracy sweep")
    args = parser.parse_args()
    if args.accuracy:
        accuracy(args.accuracy)
    path = design()
    cfg = ScanSimConfig(
        n_points=args.points, noise_mm=0.2, occlusion_fraction=0.3, outlier_fraction=0.01,
        kappa_factor=0.93, seed=1,
    )  # fmt: skip
    sim = simulate_design(path, cfg)
    with tempfile.TemporaryDirectory() as tmp:
        scan = Path(tmp) / "scan.ply"
        design_file = Path(tmp) / "design.json"
        path.save(design_file)
        write_cloud(scan, sim.points)
        rows = []
        for _ in range(args.repeats + 1):
            t0 = time.perf_counter()
            points = load_cloud(scan).points
            t1 = time.perf_counter()
            extract_axis(points, 12.5)
            t2 = time.perf_counter()
            result = validate_scan(path, points, scan_name=str(scan))
            t3 = time.perf_counter()
            write_results(result, Path(tmp) / "out", design_file, scan)
            t4 = time.perf_counter()
            rows.append((t1 - t0, t2 - t1, t3 - t2, t4 - t3, (t1 - t0) + (t4 - t2)))
    first, warm = rows[0], np.array(rows[1:])
    best = warm[np.argmin(warm[:, 4])]
    print(f"scan: {len(sim.points)} points, 1 m pipe, 25 mm ({args.repeats} warm runs, best)")
    print(f"  read PLY             {best[0]:6.2f} s")
    print(f"  axis extraction      {best[1]:6.2f} s  (alone; also inside validate)")
    print(f"  validate_scan        {best[2]:6.2f} s  (axis, springback, registration, metrics)")
    print(f"  render + write       {best[3]:6.2f} s  (metrics.json, axis.csv, png, html)")
    print(f"  fpro validate total  {best[4]:6.2f} s  (read + validate + write; target < 10 s)")
    print(f"  first run total      {first[4]:6.2f} s  (numba compile or cache load included)")
    verdict = "PASS" if result.passed else "FAIL"
    fd = result.core.similarity.frechet_mm
    print(f"  result: {verdict}, core FD {fd:.2f} mm, K {result.springback.K:.4f} (truth 1.0753)")
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"load {load[0]:.2f}, Python {platform.python_version()}"
    )
    print("command: " + " ".join([Path(sys.executable).name, *sys.argv]))


if __name__ == "__main__":
    main()
