"""Exact port closure: refine a routed pipe so that it ends in the target port.

>>> from fpro.refine import close_task
>>> result = close_task(route, task, field, scene.manufacturing.limits,
...                     machine=scene.manufacturing.machine)  # doctest: +SKIP
>>> result.closed, result.end_position_error_mm, result.path.nodes.s[-1]  # doctest: +SKIP

Method and guarantees: docs/refinement.md.
"""

from fpro.manufacturing.feasible import NodeLimits
from fpro.refine.closure import (
    ClosureResult,
    close_route,
    close_task,
    shorten_closed,
    shorten_route,
)
from fpro.refine.config import ClosureConfig, load_closure_config
from fpro.refine.free_space import FreeSpaceResult, shortest_free_space

__all__ = [
    "ClosureConfig",
    "ClosureResult",
    "FreeSpaceResult",
    "NodeLimits",
    "close_route",
    "close_task",
    "load_closure_config",
    "shorten_closed",
    "shorten_route",
    "shortest_free_space",
]
