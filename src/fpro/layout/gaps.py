"""Pairwise surface gaps of delivered pipes, on the exact tube geometry (docs/layout.md).

Two tubes of radii r_a, r_b around centre lines A and B are apart by
min |a - b| - r_a - r_b over a in A, b in B. A is sampled every :data:`GAP_SPACING_MM`
from its nodes (the Frenet-Serret integration, not the field), B is the 1 mm polyline
of ``fpro.layout.tubes`` measured point-to-segment: no collision field is involved.
"""

from __future__ import annotations

import itertools
from typing import Any

from fpro.layout.tubes import Tube

#: Sample spacing of the first pipe of a pair, mm.
GAP_SPACING_MM = 0.5


def surface_gap(path_a: Any, path_b: Any, spacing: float = GAP_SPACING_MM) -> float:
    """Smallest surface-to-surface gap (mm) between the tubes of two ``PipePath``s;
    negative where they overlap."""
    tube_b = Tube.from_path("b", path_b)
    axis = tube_b.axis_distance(path_a.sample(spacing).xyz)
    return float(axis.min()) - 0.5 * float(path_a.diameter) - tube_b.radius


def pairwise_gaps(paths: dict[str, Any]) -> dict[tuple[str, str], float]:
    """:func:`surface_gap` of every unordered pair of ``paths`` (name -> ``PipePath``)."""
    return {(a, b): surface_gap(paths[a], paths[b])
            for a, b in itertools.combinations(paths, 2)}  # fmt: skip


def gap_table(gaps: dict[tuple[str, str], float], required: dict[tuple[str, str], float]
              ) -> str:  # fmt: skip
    """The pairwise gaps as a fixed-width text table, the pairs below their gap flagged."""
    head = f"{'pipe':<12}{'pipe':<12}{'gap mm':>9}{'needs mm':>10}  ok"
    rows = [head, "-" * len(head)]
    for (a, b), gap in sorted(gaps.items(), key=lambda item: item[1]):
        need = required[(a, b)]
        rows.append(f"{a:<12}{b:<12}{gap:>9.2f}{need:>10.2f}  {'yes' if gap >= need else 'NO'}")
    return "\n".join(rows)
