"""One routing task as the environment sees it: ports, start frame, limits, bounds.

The pipe leaves the start port along ``+start.direction`` and enters the target port
along ``-target.direction`` (port directions point out of the part), so T_tar of
Eq. (14) is ``-target.direction``.

Start frame (Eq. 13) before the agent's rotation theta (Eq. 23): T0 is the start
direction; N0 is the world axis least aligned with T0 (first such axis on a tie, in
x, y, z order), made perpendicular to T0 and normalised; B0 = T0 x N0.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from fpro.errors import InputError
from fpro.manufacturing.params import BendLimits, MachineParams


def start_frame(tangent: np.ndarray) -> np.ndarray:
    """Frame (3, 3) with rows T0, N0, B0 for a start tangent (the rule above)."""
    t = np.asarray(tangent, float)
    t = t / np.linalg.norm(t)
    axis = np.zeros(3)
    axis[int(np.argmin(np.abs(t)))] = 1.0
    n = axis - (axis @ t) * t
    n /= np.linalg.norm(n)
    return np.stack([t, n, np.cross(t, n)])


@dataclass(frozen=True)
class RoutingTask:
    """Everything of a scene that one routing episode needs (mm, unit vectors)."""

    name: str
    start_position: np.ndarray  # (3,)
    start_frame: np.ndarray  # (3, 3), rows T0, N0, B0 before theta
    target_position: np.ndarray  # (3,)
    target_tangent: np.ndarray  # (3,) T_tar = -target.direction
    diameter: float
    clearance: float
    bounds_lo: np.ndarray
    bounds_hi: np.ndarray
    limits: BendLimits
    machine: MachineParams

    @property
    def collision_radius(self) -> float:
        """A centre-line point collides below this distance: diameter/2 + clearance."""
        return 0.5 * self.diameter + self.clearance

    @classmethod
    def from_scene(cls, scene: Any, task_name: str) -> RoutingTask:
        """The task ``task_name`` of a loaded scene (``fpro.scene.load_scene``)."""
        if task_name not in scene.tasks:
            known = ", ".join(sorted(scene.tasks)) or "none"
            raise InputError(f"no such pipe (known: {known})", field="pipe", value=task_name)
        task = scene.tasks[task_name]
        lo, hi = (np.asarray(b, float) for b in scene.bounds)
        start_dir = np.asarray(task.start.direction, float)
        target_dir = np.asarray(task.target.direction, float)
        return cls(
            name=task_name,
            start_position=np.asarray(task.start.position, float),
            start_frame=start_frame(start_dir),
            target_position=np.asarray(task.target.position, float),
            target_tangent=-target_dir / np.linalg.norm(target_dir),
            diameter=float(task.diameter),
            clearance=float(task.clearance),
            bounds_lo=lo,
            bounds_hi=hi,
            limits=scene.manufacturing.limits,
            machine=scene.manufacturing.machine,
        )


def bind_task(scene: Any, task_name: str, num_envs: int, field: Any = None
              ) -> tuple[Any, Any, RoutingTask, int]:
    """(scene, field, task, num_envs) of a batched routing core's constructor: ``scene`` a
    loaded scene, a built-in name or a file; ``field`` its collision field (loaded or built
    when None); ``num_envs`` checked >= 1."""
    from pathlib import Path

    from fpro.scene import load_field, load_scene

    if isinstance(scene, str | Path):
        scene = load_scene(scene)
    if int(num_envs) < 1:
        raise InputError("must be at least 1", field="num_envs", value=num_envs)
    task = RoutingTask.from_scene(scene, task_name)
    return scene, (field if field is not None else load_field(scene)), task, int(num_envs)


#: A task with a guide route of length L gets a horizon for a route of this many L.
GUIDE_HORIZON = 2.0
#: Table 1's episode length, the shortest horizon a task gets.
MIN_HORIZON_STEPS = 64


def horizon_steps(task: RoutingTask, config: Any, guide_length_mm: float | None = None) -> int:
    """``config.max_steps``, or from the task when it is None: ``horizon_factor`` x the
    estimated route length / s_max, at least Table 1's 64. The estimate is the port
    distance plus a half turn at R_min (pi R_min) plus the approach set-back (R_min),
    so a pipe whose ports face away from each other is still reachable with room for
    detours; with a guide route, at least GUIDE_HORIZON x its length (routes measured at
    about half of s_max per step)."""
    if config.max_steps is not None:
        return int(config.max_steps)
    r_min = task.limits.R_min_mm
    distance = float(np.linalg.norm(task.target_position - task.start_position))
    estimate = distance + np.pi * r_min + r_min
    if guide_length_mm is not None:
        estimate = max(estimate, GUIDE_HORIZON * guide_length_mm)
    return max(MIN_HORIZON_STEPS, int(np.ceil(config.horizon_factor * estimate / config.s_max_mm)))
