"""Whole-engine layouts: every pipe routed together, clear of the others (docs/layout.md).

>>> from fpro.layout import route_layout, write_layout        # doctest: +SKIP
>>> result = route_layout(scene, list(scene.tasks), load_field(scene), method="search")
>>> write_layout("out/route", result)                        # layout.json, layout.stl
"""

from fpro.layout.field import REACH_MM, GriddedLayoutField, LayoutField, LayoutScene
from fpro.layout.gaps import gap_table, pairwise_gaps, surface_gap
from fpro.layout.order import layout_order, pair_gap, pipe_clearances
from fpro.layout.output import LAYOUT_JSON, LAYOUT_STL, gap_report, layout_document, write_layout
from fpro.layout.router import Attempt, LayoutConfig, LayoutResult, is_delivered, route_layout
from fpro.layout.tubes import Tube, TubeSet, segment_distance

__all__ = [
    "LAYOUT_JSON",
    "LAYOUT_STL",
    "REACH_MM",
    "Attempt",
    "GriddedLayoutField",
    "LayoutConfig",
    "LayoutField",
    "LayoutResult",
    "LayoutScene",
    "Tube",
    "TubeSet",
    "gap_report",
    "gap_table",
    "is_delivered",
    "layout_document",
    "layout_order",
    "pair_gap",
    "pairwise_gaps",
    "pipe_clearances",
    "route_layout",
    "segment_distance",
    "surface_gap",
    "write_layout",
]
