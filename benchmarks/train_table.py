"""Print the raw-policy table of training runs: one row per run directory (``fpro train
--out DIR``), from its metrics.json (the best deterministic policy's episode before any
closure), then the counts over all runs (success, collision-free, MVR 0, median errors).

Usage: python benchmarks/train_table.py RUN_DIR [RUN_DIR ...]
"""

from __future__ import annotations

import json
import statistics
import sys
from pathlib import Path


def main(dirs: list[str]) -> None:
    rows = []
    for d in dirs:
        file = Path(d) / "metrics.json"
        if not file.is_file():
            print(f"{d}: no metrics.json (unfinished run)", file=sys.stderr)
            continue
        m = json.loads(file.read_text(encoding="utf-8"))
        e, ident = m["best_episode"], m["identity"]
        rows.append((ident["task"], m["config"]["seed"], e, m))
    print("| task | seed | raw success | l_align | end angle ° | end position error mm | PL mm "
          "| raw CFI "
          "| MVR % | best at update | steps/s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for task, seed, e, m in sorted(rows, key=lambda r: (r[0], r[1])):
        print(f"| {task} | {seed} | {'**yes**' if e['success'] else 'no'} | {e['l_align']:.3f} "
              f"| {e['end_angle_error_deg']:.1f} | {e['end_position_error_mm']:.1f} "
              f"| {e['pl_mm']:.0f} | {'yes' if e['cfi'] else 'no'} | {e['mvr_percent']:.1f} "
              f"| {m['best'].get('update', '—')} | {m['steps_per_s']:,.0f} |")
    if rows:
        eps = [r[2] for r in rows]
        print(f"\nruns {len(eps)}: raw success {sum(e['success'] for e in eps)}, collision-free "
              f"{sum(e['cfi'] for e in eps)}, MVR 0 {sum(e['mvr_percent'] == 0 for e in eps)}; "
              f"median l_align {statistics.median(e['l_align'] for e in eps):.3f}, median end "
              f"angle {statistics.median(e['end_angle_error_deg'] for e in eps):.1f} deg")


if __name__ == "__main__":
    main(sys.argv[1:])
