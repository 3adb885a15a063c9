"""The report's metrics tables: a short summary (one row per pipe) and every other metric
behind a ``<details>`` toggle (one row per metric, one column per pipe, so it keeps the
page's width however many metrics a run records)."""

from __future__ import annotations

import html
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from fpro.report.model import PairGap, PipeReport, format_metric

#: Where the reference length of a pipe is read from, first found wins: the lattice
#: search's shortest route between the two ports (docs/routing.md; ``search_pl_mm`` of a
#: search seed, ``policy_search_pl_mm`` once ``fpro route`` prefixes the winning seed's keys).
REFERENCE_KEYS = ("reference_pl_mm", "search_pl_mm", "policy_search_pl_mm")
#: Clearance shown: to the exact obstacle geometry, else to the collision field.
CLEARANCE_KEYS = ("exact_min_clearance_mm", "min_clearance_mm")


def _first(metrics: Mapping[str, Any], keys: Sequence[str]) -> Any:
    for key in keys:
        value = metrics.get(key)
        if value is not None:
            return value
    return None


def _number(value: Any) -> float | None:
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | float | np.number):
        return None
    value = float(value)
    return None if math.isnan(value) else value


def delivered(metrics: Mapping[str, Any]) -> bool | None:
    """Closed on its port and collision-free; None when either is unknown."""
    closed, free = metrics.get("closed"), metrics.get("collision_free")
    if closed is None or free is None:
        return None
    return bool(closed) and bool(free)


def reference_ratio(metrics: Mapping[str, Any]) -> float | None:
    """PL over the reference length (:data:`REFERENCE_KEYS`); None without one."""
    pl, ref = _number(metrics.get("pl_mm")), _number(_first(metrics, REFERENCE_KEYS))
    return None if pl is None or ref is None or ref <= 0.0 else pl / ref


@dataclass(frozen=True)
class Column:
    """One summary column: header (with unit), hover explanation, value, number format and
    the metrics keys it shows (those are left out of the details table)."""

    header: str
    title: str
    value: Callable[[Mapping[str, Any]], Any]
    spec: str
    keys: tuple[str, ...] = ()


def _key(key: str) -> Callable[[Mapping[str, Any]], Any]:
    return lambda m: m.get(key)


#: The summary table, after the pipe's name.
SUMMARY: tuple[Column, ...] = (
    Column("delivered", "closed on its port and collision-free", delivered, ""),
    Column("PL (mm)", "pipe length", _key("pl_mm"), ".1f", ("pl_mm",)),
    Column("PL / reference", "pipe length over the lattice search's shortest route "
           "(not reachable in general: docs/benchmarks.md)", reference_ratio, ".2f"),
    Column("clearance (mm)", "smallest distance from the tube to an obstacle (exact geometry)",
           lambda m: _first(m, CLEARANCE_KEYS), ".2f", ("exact_min_clearance_mm",)),
    Column("MVR (%)", "manufacturability violation rate: share of samples beyond Eq. 11 or "
           "the die bound", _key("mvr_percent"), ".2f", ("mvr_percent",)),
    Column("end error (mm)", "distance of the pipe's end from the target port",
           _key("end_position_error_mm"), ".3f", ("end_position_error_mm",)),
    Column("end angle (°)", "angle between the pipe's end and the target port's axis",
           _key("end_angle_error_deg"), ".3f", ("end_angle_error_deg",)),
    Column("time (s)", "wall time of routing this pipe", _key("wall_s"), ".1f", ("wall_s",)),
)
#: Keys the summary shows as they are, so the details table leaves them out.
SUMMARY_KEYS = frozenset(k for c in SUMMARY for k in c.keys)


def _cell(value: Any, spec: str, tag: str = "td") -> str:
    cls = ""
    if isinstance(value, bool | np.bool_):
        cls = ' class="yes"' if value else ' class="no"'
    return f"<{tag}{cls}>{html.escape(format_metric(value, spec))}</{tag}>"


def summary_table(pipes: Sequence[PipeReport]) -> str:
    """One row per pipe: :data:`SUMMARY`'s columns, units in the headers."""
    head = "<th>pipe</th>" + "".join(
        f'<th title="{html.escape(c.title)}">{html.escape(c.header)}</th>' for c in SUMMARY)
    rows = []
    for pipe in pipes:
        metrics = pipe.metrics or {}
        cells = "".join(_cell(c.value(metrics), c.spec) for c in SUMMARY)
        rows.append(f"<tr><td>{html.escape(pipe.name)}</td>{cells}</tr>")
    return ('<table class="summary">\n<tr>' + head + "</tr>\n" + "\n".join(rows)
            + "\n</table>")


#: Rows of the report's gap table: the closest pairs (all of them are in layout.json).
GAP_ROWS = 20


def gap_table(gaps: Sequence[PairGap]) -> str:
    """The closest pairs of a layout, nearest first: measured surface gap against the one
    required (docs/layout.md); "" for no pairs."""
    if not gaps:
        return ""
    rows = []
    for gap in sorted(gaps, key=lambda g: g.gap_mm)[:GAP_ROWS]:
        ok = gap.gap_mm >= gap.required_mm
        rows.append(f"<tr><td>{html.escape(gap.a)}</td><td>{html.escape(gap.b)}</td>"
                    f"<td>{gap.gap_mm:.2f}</td><td>{gap.required_mm:.2f}</td>"
                    f"<td>{'yes' if ok else 'NO'}</td></tr>")
    shown = "" if len(gaps) <= GAP_ROWS else f" (the closest {GAP_ROWS} of {len(gaps)})"
    return (f"<h3>Pairwise surface gaps{shown}</h3>\n"
            '<table class="summary">\n<tr><th>pipe</th><th>pipe</th>'
            '<th title="smallest surface-to-surface distance of the two tubes, exact geometry">'
            "gap mm</th><th>required mm</th><th>held</th></tr>\n" + "\n".join(rows)
            + "\n</table>")


def detail_keys(pipes: Sequence[PipeReport]) -> list[str]:
    """Every metrics key not in the summary, in order of first appearance."""
    keys: dict[str, None] = {}
    for pipe in pipes:
        for key in pipe.metrics or {}:
            if key not in SUMMARY_KEYS:
                keys.setdefault(key)
    return list(keys)


def details_table(pipes: Sequence[PipeReport]) -> str:
    """The other metrics, one row per key and one column per pipe, inside ``<details>``;
    empty when there are none."""
    keys = detail_keys(pipes)
    if not keys:
        return ""
    head = "<th>metric</th>" + "".join(f"<th>{html.escape(p.name)}</th>" for p in pipes)
    rows = []
    for key in keys:
        cells = "".join(_cell((p.metrics or {}).get(key), "") for p in pipes)
        rows.append(f"<tr><td>{html.escape(key)}</td>{cells}</tr>")
    return (f"<details><summary>All other metrics ({len(keys)})</summary>\n"
            '<table class="details">\n<tr>' + head + "</tr>\n" + "\n".join(rows)
            + "\n</table>\n</details>")

