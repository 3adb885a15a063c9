"""Whether a task's pipe can leave its start port and enter its target port at all: the
port point clear of the obstacles by the tube radius, and a free straight run along the
port's direction (docs/scene-format.md, "Ports"). ``fpro scene check`` tables it and
``fpro route`` warns before routing a task that fails it."""

from __future__ import annotations

from typing import Any

import numpy as np

#: A port's direction counts as free when this straight run out of the port is, mm.
PORT_RUN_MM = 60.0


def port_problem(field: Any, port: Any, radius: float) -> str | None:
    """Why a tube of ``radius`` cannot leave ``port`` (a sentence naming it), else None."""
    distance = float(field.distance(port.position[None])[0])
    if distance < radius:
        return (f"port {port.name!r} lies {distance:.1f} mm from an obstacle, inside the "
                f"tube radius {radius:g} mm")  # fmt: skip
    run = port.position + np.linspace(0.0, PORT_RUN_MM, 31)[:, None] * port.direction
    if field.collides(run, radius).any():
        return (f"port {port.name!r} has no free {PORT_RUN_MM:g} mm straight run along its "
                f"direction for a tube of radius {radius:g} mm")  # fmt: skip
    return None


def task_port_problems(field: Any, task: Any) -> list[str]:
    """:func:`port_problem` of a task's start and target ports, those that fail."""
    found = (port_problem(field, port, task.radius) for port in (task.start, task.target))
    return [problem for problem in found if problem is not None]
