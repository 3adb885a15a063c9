"""``results.csv`` (one row per run) and ``tables.md``: the paper's Tables 2 and 3 measured.

Spread: per pipe, mean ± sample standard deviation over seeds; per method (Table 3), the
mean over pipes for each seed, then mean ± standard deviation of those over seeds. CFI is
counted as collisions out of runs. Tables 2 and 3 are on the raw routes (what each method
produced, the paper's comparison); the refined table shows the Frenet methods after the
exact port closure (``fpro.refine``), reported separately as the paper's protocol asks.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fpro.bench import paper
from fpro.methods.result import MethodResult

#: Columns of results.csv: raw metrics, then the refinement's (Frenet methods; else empty).
CSV_COLUMNS = (
    "method", "pipe", "seed", "steps", "wall_s", "pl_mm", "cfi", "mvr_percent", "l_align",
    "end_position_error_mm", "end_angle_error_deg", "success", "closed", "refined_pl_mm",
    "refined_collision_free", "refined_mvr_percent", "refined_end_position_error_mm",
    "refined_end_angle_error_deg", "refine_wall_s",
)  # fmt: skip
RAW_CSV = ("pl_mm", "cfi", "mvr_percent", "l_align", "end_position_error_mm",
           "end_angle_error_deg", "success")  # fmt: skip
REFINED_CSV = {"closed": "closed", "refined_pl_mm": "pl_mm",
               "refined_collision_free": "collision_free", "refined_mvr_percent": "mvr_percent",
               "refined_end_position_error_mm": "end_position_error_mm",
               "refined_end_angle_error_deg": "end_angle_error_deg",
               "refine_wall_s": "wall_s"}  # fmt: skip
#: Table 2's methods (FPRO against the Cartesian routers and the search reference).
TABLE2_METHODS = ("fpro", "m-slpr", "slpr", "search")
NA = "n/a"
MISSING = "—"


def _cell(value: object) -> object:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    if isinstance(value, bool | np.bool_):
        return int(bool(value))
    if isinstance(value, float | np.floating):
        return f"{float(value):.6g}"
    return value


def results_csv(results: Sequence[MethodResult]) -> str:
    """One row per run (CSV_COLUMNS); booleans as 0/1, missing values empty."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for r in results:
        refined = r.refined or {}
        row = [r.method, r.pipe, r.seed, r.steps, r.wall_s]
        row += [r.metrics.get(k) for k in RAW_CSV]
        row += [refined.get(k) for k in REFINED_CSV.values()]
        writer.writerow([_cell(v) for v in row])
    return out.getvalue()


@dataclass(frozen=True)
class Table:
    """A titled table of strings (rendered to Markdown and HTML alike)."""

    title: str
    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    note: str = ""

    def markdown(self) -> str:
        lines = [f"### {self.title}", ""]
        lines.append("| " + " | ".join(self.header) + " |")
        lines.append("|" + "---|" * len(self.header))
        lines += ["| " + " | ".join(row) + " |" for row in self.rows]
        if self.note:
            lines += ["", self.note]
        return "\n".join(lines) + "\n"


def _num(values: Sequence[float], spec: str) -> str:
    """mean ± sample std (std only with 2+ values); MISSING without finite values."""
    arr = np.array([v for v in values if v is not None], dtype=float)
    arr = arr[np.isfinite(arr)]
    if arr.size == 0:
        return MISSING
    if arr.size == 1:
        return format(arr[0], spec)
    return f"{format(arr.mean(), spec)} ± {format(arr.std(ddof=1), spec)}"


def _collisions(flags: Sequence[object]) -> str:
    """'k/n' runs with a collision (CFI false)."""
    known = [bool(f) for f in flags if f is not None]
    return f"{sum(not f for f in known)}/{len(known)}" if known else MISSING


def _label(method: str) -> str:
    return paper.LABELS.get(method, method)


def _group(results: Sequence[MethodResult]) -> dict[tuple[str, str], list[MethodResult]]:
    groups: dict[tuple[str, str], list[MethodResult]] = {}
    for r in results:
        groups.setdefault((r.method, r.pipe), []).append(r)
    return groups


def table2(results: Sequence[MethodResult], methods: Sequence[str], pipes: Sequence[str],
           unavailable: Sequence[str], with_paper: bool) -> Table:
    """Table 2: PL, CFI, MVR per pipe for FPRO, m-SLPR, SLPR and the search reference."""
    shown = [m for m in TABLE2_METHODS if m in methods]
    groups = _group(results)
    header = ["Pipe"]
    for m in shown:
        header += [f"{_label(m)} PL (mm)", f"{_label(m)} collisions", f"{_label(m)} MVR (%)"]
    rows = []
    for pipe in [*pipes, "Average"]:
        row = [pipe]
        for m in shown:
            if m in unavailable:
                row += [NA] * 3
                continue
            runs = [r for p in pipes for r in groups.get((m, p), [])] if pipe == "Average" \
                else groups.get((m, pipe), [])
            ref = paper.TABLE2.get(m, {}) if with_paper else {}
            if pipe == "Average":
                pl = _mean_of_seeds(runs, "pl_mm", ".1f")
                mvr = _mean_of_seeds(runs, "mvr_percent", ".1f")
                p3 = paper.TABLE3.get(m)
                pp = (p3[1], f"{p3[2]}/8", p3[3]) if p3 and ref else None
            else:
                pl = _num([r.metrics.get("pl_mm") for r in runs], ".1f")
                mvr = _num([r.metrics.get("mvr_percent") for r in runs], ".1f")
                p2 = ref.get(pipe)
                pp = (p2[0], "✓" if p2[1] else "×", p2[2]) if p2 else None
            cfi = _collisions([r.metrics.get("cfi") for r in runs])
            if pp is None:
                row += [pl, cfi, mvr]
            else:
                row += [f"{pl} ({pp[0]:.1f})", f"{cfi} ({pp[1]})", f"{mvr} ({pp[2]:.1f})"]
        rows.append(tuple(row))
    note = ("Raw routes. Measured mean ± std over seeds"
            + ("; the paper's value in parentheses where it reports one" if with_paper else "")
            + ". Collisions: runs whose route is not collision-free.")
    if any(m in unavailable for m in shown):
        note += f" {NA}: method not available ({', '.join(m for m in shown if m in unavailable)})."
    return Table("Table 2: FPRO against the Cartesian routers and the search reference",
                 tuple(header), tuple(rows), note)


def _per_seed_means(runs: Sequence[MethodResult], key: str) -> list[float]:
    """For each seed, the mean of ``key`` over the pipes it ran."""
    by_seed: dict[int, list[float]] = {}
    for r in runs:
        value = r.metrics.get(key)
        if value is not None and math.isfinite(float(value)):
            by_seed.setdefault(r.seed, []).append(float(value))
    return [float(np.mean(v)) for _, v in sorted(by_seed.items())]


def _mean_of_seeds(runs: Sequence[MethodResult], key: str, spec: str) -> str:
    return _num(_per_seed_means(runs, key), spec)


def table3(results: Sequence[MethodResult], methods: Sequence[str], pipes: Sequence[str],
           unavailable: Sequence[str], with_paper: bool) -> Table:
    """Table 3: averages of l_align, PL, CFI and MVR per method (plus the success rate)."""
    order = [m for m in ("td3", "sac", "ppg", "fpro-n", "fpro-r", "fpro", "m-slpr", "slpr",
                         "search") if m in methods]  # fmt: skip
    order += [m for m in methods if m not in order]
    groups = _group(results)
    header: tuple[str, ...] = ("Method", "l_align", "PL (mm)", "collisions", "MVR (%)",
                               "reached port")
    if with_paper:
        header += ("paper l_align", "paper PL (mm)", "paper collisions", "paper MVR (%)")

    def ref(m: str) -> tuple[str, ...]:
        return _paper3(m) if with_paper else ()

    rows = []
    for m in order:
        if m in unavailable:
            rows.append((_label(m), *([NA] * 5), *ref(m)))
            continue
        runs = [r for p in pipes for r in groups.get((m, p), [])]
        rows.append((
            _label(m),
            _mean_of_seeds(runs, "l_align", ".3f"),
            _mean_of_seeds(runs, "pl_mm", ".1f"),
            _collisions([r.metrics.get("cfi") for r in runs]),
            _mean_of_seeds(runs, "mvr_percent", ".2f"),
            _rate([r.metrics.get("success") for r in runs]),
            *ref(m),
        ))  # fmt: skip
    note = ("Raw routes, averaged over the pipes for each seed, then mean ± std over seeds. "
            "Collisions and reached port count runs.")
    if with_paper:
        note += " Paper: Table 3 (Cartesian routers: Table 2's averages, no l_align reported)."
    return Table("Table 3: averages per method", header, tuple(rows), note)


def _rate(flags: Sequence[object]) -> str:
    known = [bool(f) for f in flags if f is not None]
    return f"{sum(known)}/{len(known)}" if known else MISSING


def _paper3(method: str) -> tuple[str, str, str, str]:
    ref = paper.TABLE3.get(method)
    if ref is None:
        return (MISSING,) * 4
    l_align, pl, collisions, mvr = ref
    return (MISSING if l_align is None else f"{l_align:.3f}", f"{pl:.2f}", f"{collisions}/8",
            f"{mvr:.2f}")


def refined_table(results: Sequence[MethodResult], methods: Sequence[str],
                  pipes: Sequence[str]) -> Table:
    """The Frenet methods after ``fpro.refine.close_task`` (exact port closure)."""
    groups = _group(results)
    header = ("Method", "closed", "PL (mm)", "collision-free", "MVR (%)",
              "end position error (mm)", "end angle error (°)")
    rows = []
    for m in methods:
        runs = [r for p in pipes for r in groups.get((m, p), []) if r.refined is not None]
        if not runs:
            continue
        refined = [r.refined or {} for r in runs]
        rows.append((
            _label(m),
            _rate([d.get("closed") for d in refined]),
            _num([d.get("pl_mm") for d in refined], ".1f"),
            _rate([d.get("collision_free") for d in refined]),
            _num([d.get("mvr_percent") for d in refined], ".2f"),
            _num([d.get("end_position_error_mm") for d in refined], ".3f"),
            _num([d.get("end_angle_error_deg") for d in refined], ".3f"),
        ))  # fmt: skip
    note = ("After the exact port closure (docs/refinement.md), over all runs: mean ± std; "
            "closed and collision-free count runs.")
    return Table("Refined: Frenet methods after exact port closure", header, tuple(rows), note)


def paper_comparable(scene_name: str, pipes: Sequence[str]) -> bool:
    """The paper's numbers are shown beside the measured ones on its own tasks only: the
    built-in ``aeroengine`` scene (a reconstruction of the paper's) and its Pipe-1..8."""
    return scene_name == "aeroengine" and set(pipes) <= set(paper.PIPES)


def tables(results: Sequence[MethodResult], methods: Sequence[str], pipes: Sequence[str],
           unavailable: Sequence[str], with_paper: bool) -> list[Table]:
    """The tables of ``tables.md``, in order."""
    out = [table3(results, methods, pipes, unavailable, with_paper)]
    if any(m in methods for m in TABLE2_METHODS):
        out.insert(0, table2(results, methods, pipes, unavailable, with_paper))
    refined = refined_table(results, methods, pipes)
    if refined.rows:
        out.append(refined)
    return out


def tables_markdown(all_tables: Sequence[Table], preamble: str) -> str:
    """``tables.md``: the preamble (scene, budget, seeds, what was not available), tables."""
    return "\n".join([preamble.rstrip() + "\n", *(t.markdown() for t in all_tables)])
