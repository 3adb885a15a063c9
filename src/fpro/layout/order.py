"""The layout's stated rules from the scene: the routing order and the gap each pair of
pipes keeps (docs/layout.md)."""

from __future__ import annotations

from typing import Any


def pipe_clearances(scene: Any) -> dict[str, float]:
    """Surface gap (mm) each pipe keeps to the others: its ``pipe_clearance``, else the
    scene's (docs/scene-format.md)."""
    spec = scene.spec
    return {p.name: float(spec.pipe_clearance if p.pipe_clearance is None else p.pipe_clearance)
            for p in spec.pipes}  # fmt: skip


def pair_gap(clearances: dict[str, float], a: str, b: str) -> float:
    """The gap pipes ``a`` and ``b`` keep: the larger of their two clearances."""
    return max(clearances[a], clearances[b])


def layout_order(scene: Any, names: list[str]) -> list[str]:
    """Longest port distance first (a long pipe has the fewest free corridors and the
    most to lose from a detour), ties by the larger tube, then by name."""
    tasks = scene.tasks
    return sorted(names, key=lambda n: (-round(tasks[n].port_distance, 6),
                                        -tasks[n].diameter, n))  # fmt: skip
