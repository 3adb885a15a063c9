"""Print the raw-policy table of training runs: one row per run directory (``fpro train
--out DIR``), from its metrics.json (the best deterministic policy's episode before any
closure), the env steps to its first successful evaluation (progress.csv; sample
efficiency), then the counts over all runs (success, collision-free, MVR 0, median errors).

Usage: python benchmarks/train_table.py RUN_DIR [RUN_DIR ...]
"""

from __future__ import annotations

import csv
import json
import statistics
import sys
from pathlib import Path


def first_success_steps(run_dir: Path) -> int | None:
    """Env steps at the first evaluation whose deterministic episode succeeded, or None."""
    file = run_dir / "progress.csv"
    if not file.is_file():
        return None
    with file.open(encoding="utf-8", newline="") as f:
        for row in csv.DictReader(f):
            if float(row["eval_success"] or 0) > 0:
                return int(float(row["steps"]))
    return None


def main(dirs: list[str]) -> None:
    rows = []
    for d in dirs:
        file = Path(d) / "metrics.json"
        if not file.is_file():
            print(f"{d}: no metrics.json (unfinished run)", file=sys.stderr)
            continue
        m = json.loads(file.read_text(encoding="utf-8"))
        e, ident = m["best_episode"], m["identity"]
        m["first_success"] = first_success_steps(Path(d))
        rows.append((ident["task"], m["config"]["seed"], e, m))
    print("| task | seed | raw success | l_align | end angle ° | end position error mm | PL mm "
          "| raw CFI "
          "| MVR % | best at update | first success at M steps | steps/s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for task, seed, e, m in sorted(rows, key=lambda r: (r[0], r[1])):
        print(f"| {task} | {seed} | {'**yes**' if e['success'] else 'no'} | {e['l_align']:.3f} "
              f"| {e['end_angle_error_deg']:.1f} | {e['end_position_error_mm']:.1f} "
              f"| {e['pl_mm']:.0f} | {'yes' if e['cfi'] else 'no'} | {e['mvr_percent']:.1f} "
              f"| {m['best'].get('update', '—')} | {_millions(m['first_success'])} "
              f"| {m['steps_per_s']:,.0f} |")
    if rows:
        eps = [r[2] for r in rows]
        print(f"\nruns {len(eps)}: raw success {sum(e['success'] for e in eps)}, collision-free "
              f"{sum(e['cfi'] for e in eps)}, MVR 0 {sum(e['mvr_percent'] == 0 for e in eps)}; "
              f"median l_align {statistics.median(e['l_align'] for e in eps):.3f}, median end "
              f"angle {statistics.median(e['end_angle_error_deg'] for e in eps):.1f} deg")
        firsts = [r[3]["first_success"] for r in rows if r[3]["first_success"] is not None]
        if firsts:
            median = _millions(statistics.median(firsts))
            print(f"first success: {len(firsts)} runs, median {median} M steps")


def _millions(steps: float | None) -> str:
    return "—" if steps is None else f"{steps / 1e6:.2f}"


if __name__ == "__main__":
    main(sys.argv[1:])
