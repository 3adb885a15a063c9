"""The report and the scene view in headless Chromium at 1400 x 1000: page width, 3D scale,
console errors, screenshots.

    .venv/bin/python benchmarks/report_screenshot.py --routed out/demo --out /tmp/shots
    .venv/bin/python benchmarks/report_screenshot.py --pipe Pipe-1 --out /tmp/shots  # routes

``--routed DIR`` re-renders the report from a finished ``fpro route``/``fpro demo`` output
(``DIR/<pipe>/path.json`` and ``metrics.json``; programs rebuilt, training logs of the
shipped policies); without it the pipes are routed first (``fpro route --method search``).
Writes ``OUT/report.png``, ``OUT/scene.png`` (the window, as a reader first sees it) and,
with ``--full``, ``OUT/report_full.png`` (the whole page). Exits 1 when a page is wider than
the window, a 3D view is not at true scale, or the console shows an error. Needs Chromium
(Debian: ``apt-get install chromium``).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import subprocess
import sys
import time
from pathlib import Path

#: A 3D scene counts as true scale when its aspect ratios match its ranges this closely.
SCALE_TOLERANCE = 1e-3


def rerender(routed: Path, scene_name: str, out: Path) -> Path:
    """``out/report.html`` from the pipes stored under ``routed``."""
    from fpro.errors import FproError
    from fpro.geometry.path import PipePath
    from fpro.manufacturing.program import build_program
    from fpro.report import PipeReport, write_report
    from fpro.route import shipped_policy
    from fpro.scene import load_scene

    scene = load_scene(scene_name)
    limits, machine = scene.manufacturing.limits, scene.manufacturing.machine
    order = {name: i for i, name in enumerate(scene.tasks)}
    folders = sorted((f for f in routed.iterdir() if (f / "path.json").is_file()),
                     key=lambda f: (order.get(f.name, len(order)), f.name))
    pipes = []
    for folder in folders:
        path = PipePath.load(folder / "path.json")
        metrics = json.loads((folder / "metrics.json").read_text(encoding="utf-8"))
        try:
            program = build_program(path, machine, limits)
        except FproError:
            program = None
        policy = shipped_policy(scene.name, folder.name)
        log = policy.with_suffix(".progress.csv") if policy is not None else None
        pipes.append(PipeReport(folder.name, path, program, metrics,
                                log if log is not None and log.is_file() else None))
    return write_report(out, pipes, scene, title=f"fpro route: {scene.name}")


def route(scene: str, pipes: list[str], out: Path) -> Path:
    """Route with the search (no training) and return the report it wrote."""
    which = [a for p in pipes for a in ("--pipe", p)] or ["--all"]
    cmd = [str(Path(sys.executable).parent / "fpro"), "route", "--scene", scene, *which,
           "--method", "search", "--out", str(out)]
    print("$", shlex.join(cmd), flush=True)
    subprocess.run(cmd, check=False)  # exit 1 = some pipe not delivered: still a report
    return out / "report.html"


def verdict(name: str, check, seconds: float) -> bool:
    """Print one page's measurements; True when it passes."""
    scale = check.scale_errors()
    ok = (check.fits and not check.errors and check.webgl and bool(scale)
          and max(scale) <= SCALE_TOLERANCE)
    print(f"{name:<8} window {check.inner_width} px, page {check.scroll_width} x "
          f"{check.scroll_height} px ({'fits' if check.fits else 'TOO WIDE'}); "
          f"{check.plots} plots, WebGL {'yes' if check.webgl else 'NO'}; 3D scale error "
          f"{', '.join(f'{e:.1e}' for e in scale) or 'no 3D view'}; console errors "
          f"{len(check.errors)}; {seconds:.0f} s -> {'ok' if ok else 'FAIL'}")
    for error in check.errors:
        print(f"    console: {error}")
    return ok


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="aeroengine")
    parser.add_argument("--pipe", action="append", default=[], help="tasks (default: all)")
    parser.add_argument("--routed", type=Path, help="re-render this route output instead")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--full", action="store_true", help="also the whole report page")
    args = parser.parse_args()

    from fpro.report.browser import WINDOW, check_page, find_chromium
    from fpro.report.scene_view import write_scene_html
    from fpro.scene import load_scene

    chromium = find_chromium()
    if chromium is None:
        sys.exit("no chromium: apt-get install chromium")
    print(f"{os.cpu_count()} cores; {chromium}; window {WINDOW[0]} x {WINDOW[1]}")
    print("$", shlex.join(["python", *sys.argv]))
    args.out.mkdir(parents=True, exist_ok=True)
    report = (rerender(args.routed, args.scene, args.out / "report") if args.routed
              else route(args.scene, args.pipe, args.out / "route"))
    scene_page = args.out / "scene.html"
    write_scene_html(load_scene(args.scene), scene_page)
    ok = True
    for name, page in (("report", report), ("scene", scene_page)):
        tick = time.perf_counter()
        check = check_page(page, args.out / f"{name}.png", chromium=chromium)
        ok &= verdict(name, check, time.perf_counter() - tick)
        if args.full and name == "report":
            check_page(page, args.out / "report_full.png", (WINDOW[0], check.scroll_height),
                       chromium=chromium)
    print(f"screenshots in {args.out}")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
