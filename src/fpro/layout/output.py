"""``layout.json`` and ``layout.stl`` of a layout run (docs/layout.md), written atomically."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fpro.io import atomic_write_json, atomic_write_text, json_safe
from fpro.layout.gaps import pairwise_gaps
from fpro.layout.order import pair_gap
from fpro.layout.router import LayoutResult

LAYOUT_JSON = "layout.json"
LAYOUT_STL = "layout.stl"


def gap_report(paths: dict[str, Any], clearances: dict[str, float]
               ) -> tuple[dict[tuple[str, str], float], dict[tuple[str, str], float]]:  # fmt: skip
    """(measured, required) surface gap of every pair of ``paths`` (name -> PipePath),
    mm; ``clearances``: each pipe's ``pipe_clearance`` (``fpro.layout.pipe_clearances``)."""
    gaps = pairwise_gaps(paths)
    required = {pair: pair_gap(clearances, *pair) for pair in gaps}
    return gaps, required


def layout_document(result: LayoutResult, gaps: dict[tuple[str, str], float],
                    required: dict[tuple[str, str], float]) -> dict[str, Any]:  # fmt: skip
    """The content of ``layout.json``."""
    delivered = set(result.delivered)
    pairs = [{"pipes": [a, b], "gap_mm": gap, "required_mm": required[(a, b)],
              "ok": gap >= required[(a, b)], "both_delivered": {a, b} <= delivered}
             for (a, b), gap in sorted(gaps.items())]  # fmt: skip
    held = [p["gap_mm"] for p in pairs if p["both_delivered"]]
    return json_safe({
        "order_rule": "longest port distance first",
        "order": result.order,
        "delivered": result.delivered,
        "delivered_count": len(result.delivered),
        "pipes": len(result.order),
        "pipe_clearance_mm": result.clearances,
        "min_gap_mm": min(held) if held else None,
        "all_gaps_held": all(p["ok"] for p in pairs if p["both_delivered"]),
        "pairs": pairs,
        "rerouted": result.rerouted,
        "ripups": result.ripups,
        "failures": result.failures,
        "attempts": [{"pipe": a.pipe, "delivered": a.delivered, "message": a.message,
                      "blocked_by": a.blocked_by, "wall_s": a.wall_s}
                     for a in result.attempts],
        "wall_s": result.wall_s,
    })


def write_layout(out_dir: str | Path, result: LayoutResult,
                 gaps: dict[tuple[str, str], float] | None = None,
                 required: dict[tuple[str, str], float] | None = None) -> dict[str, Path]:
    """Write ``layout.json`` and ``layout.stl`` (one named solid per routed tube); both are
    rendered before either is written."""
    from fpro.scene.export import stl_text

    if gaps is None or required is None:
        gaps, required = gap_report(result.paths(), result.clearances)
    document = layout_document(result, gaps, required)
    stl = stl_text([(name, path.to_mesh()) for name, path in result.paths().items()])
    out = Path(out_dir)
    files = {"json": out / LAYOUT_JSON, "stl": out / LAYOUT_STL}
    atomic_write_json(files["json"], document)
    atomic_write_text(files["stl"], stl)
    return files
