"""Print the machine-program table of routed pipes: one row per pipe folder of ``fpro route
--out DIR`` (or ``fpro demo``), from its metrics.json and program.json: closed, PL, whether
the program is manufacturable, and its chatter events (docs/manufacturing.md); then the
counts over all pipes. Two folders side by side (before and after a change) print both.

Usage: python benchmarks/program_table.py OUT_DIR [OUT_DIR_AFTER]
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def pipe_rows(out_dir: Path) -> dict[str, dict]:
    """pipe -> {closed, pl_mm, manufacturable, events} of every pipe folder in ``out_dir``."""
    rows = {}
    for metrics_file in sorted(out_dir.glob("*/metrics.json")):
        folder = metrics_file.parent
        metrics = json.loads(metrics_file.read_text(encoding="utf-8"))
        program_file = folder / "program.json"
        program = json.loads(program_file.read_text(encoding="utf-8")) \
            if program_file.is_file() else {}  # fmt: skip
        chatter = program.get("chatter") or {}
        events = chatter.get("events", [])
        rows[folder.name] = {
            "closed": bool(metrics.get("closed")) and bool(metrics.get("collision_free")),
            "pl_mm": float(metrics["pl_mm"]),
            "manufacturable": bool(program.get("manufacturable")),
            "events": events,
        }
    return rows


def describe(events: list[dict]) -> str:
    """Short text of chatter events: axis, s range, amplitude."""
    parts = []
    for e in events:
        amplitude = e.get("amplitude_deg", e.get("amplitude_mm"))
        unit = "deg" if "amplitude_deg" in e else "mm"
        parts.append(f"{e['axis']} {e['s_start_mm']:.0f}-{e['s_end_mm']:.0f} mm "
                     f"{amplitude:.1f} {unit}")  # fmt: skip
    return "; ".join(parts) or "-"


def main(dirs: list[str]) -> None:
    tables = [pipe_rows(Path(d)) for d in dirs]
    pipes = sorted(set().union(*tables))
    head = "| pipe | " + " | ".join(
        f"closed ({i}) | PL mm ({i}) | manufacturable ({i}) | chatter ({i})"
        for i in range(1, len(dirs) + 1))  # fmt: skip
    print(head + " |")
    print("|---" * (1 + 4 * len(dirs)) + "|")
    for pipe in pipes:
        cells = []
        for table in tables:
            r = table.get(pipe)
            if r is None:
                cells += ["—"] * 4
                continue
            cells += ["yes" if r["closed"] else "no", f"{r['pl_mm']:.1f}",
                      "yes" if r["manufacturable"] else "NO", describe(r["events"])]  # fmt: skip
        print(f"| {pipe} | " + " | ".join(cells) + " |")
    for d, table in zip(dirs, tables, strict=True):
        closed = [r for r in table.values() if r["closed"]]
        good = [r for r in closed if r["manufacturable"]]
        print(f"{d}: {len(closed)} of {len(table)} delivered, {len(good)} of them "
              f"manufacturable as designed, total PL of the delivered "
              f"{sum(r['pl_mm'] for r in closed):.1f} mm")  # fmt: skip


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
