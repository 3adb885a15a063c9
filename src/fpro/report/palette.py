"""The colours and line styles of every fpro figure: HTML report, PNG figures, scene view, bench.

One module, so a pipe has the same colour in the interactive page, in its PNG and in the
scene view, and no pipe is drawn in the obstacles' grey. A pipe's colour follows its task's
position in the scene (:func:`pipe_colours`), not its position in one run's list, so
``fpro route --pipe Pipe-3`` draws Pipe-3 as ``fpro route --all`` does.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

#: Pipes, in task order: matplotlib's tab10 and tab20 shades without their greys (a pipe
#: must never look like an obstacle), dark shades first.
PIPE_COLOURS: tuple[str, ...] = (
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
    "#8c564b", "#e377c2", "#bcbd22", "#17becf", "#393b79",
    "#aec7e8", "#ffbb78", "#98df8a", "#ff9896", "#c5b0d5",
    "#c49c94", "#f7b6d2", "#dbdb8d", "#9edae5", "#637939",
)  # fmt: skip
#: Obstacles in the report (HTML and PNG): one light grey, see-through.
OBSTACLE_COLOUR = "#8c96a0"
OBSTACLE_OPACITY = 0.18
#: Obstacles are lighter in the PNG, where every face of a solid is drawn at once.
OBSTACLE_PNG_ALPHA = 0.10
#: Obstacle groups of the scene view (muted, so the pipes' task lines stand out).
GROUP_COLOURS: tuple[str, ...] = (
    "#8da0cb", "#e5c494", "#a6d854", "#fc8d62", "#b3b3cc", "#66c2a5", "#e78ac3",
    "#ffd92f", "#80b1d3", "#bc80bd", "#ccebc5", "#d8b365", "#bebada", "#fdb462",
)  # fmt: skip
PORT_COLOUR = "#333333"
#: Manufacturing limits (Eq. 19) and targets (ε_final), dashed, in every figure.
LIMIT_COLOUR = "#555555"
LIMIT_WIDTH = 1.0
#: The same dashed line as matplotlib keyword arguments.
LIMIT_STYLE: dict[str, Any] = {"color": LIMIT_COLOUR, "linestyle": "--",
                               "linewidth": LIMIT_WIDTH}
#: Resolution of every PNG figure.
DPI = 120


def series_colour(index: int) -> str:
    """The ``index``-th colour of the palette (pipes, or methods in the bench's figures)."""
    return PIPE_COLOURS[index % len(PIPE_COLOURS)]


def pipe_colours(names: Iterable[str], tasks: Sequence[str] = ()) -> dict[str, str]:
    """Colour of each pipe: a task of the scene (``tasks``, in scene order) takes the colour
    of its position there, any other name the next colour after the tasks."""
    order = {task: i for i, task in enumerate(tasks)}
    out: dict[str, str] = {}
    extra = len(order)
    for name in names:
        if name in order:
            out[name] = series_colour(order[name])
        else:
            out[name] = series_colour(extra)
            extra += 1
    return out


def group_colour(index: int) -> str:
    return GROUP_COLOURS[index % len(GROUP_COLOURS)]


def rgb(colour: str) -> tuple[float, float, float]:
    """``#rrggbb`` as an (r, g, b) triple in [0, 1] (matplotlib's form)."""
    return tuple(int(colour[k:k + 2], 16) / 255 for k in (1, 3, 5))  # type: ignore[return-value]


def rgba(colour: str, alpha: float) -> tuple[float, float, float, float]:
    return (*rgb(colour), alpha)
