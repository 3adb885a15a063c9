"""RGB frames of a route for videos: obstacles, ports and the pipe so far (matplotlib Agg)."""

from __future__ import annotations

from typing import Any

import numpy as np

from fpro.env.task import RoutingTask

#: At most this many obstacle-surface points are drawn (a fixed stride of the field grid).
MAX_OBSTACLE_POINTS = 4000
#: Port arrows are drawn this long, mm.
PORT_ARROW_MM = 60.0


def obstacle_surface_points(
    field: Any, lo: np.ndarray, hi: np.ndarray, max_points: int = MAX_OBSTACLE_POINTS
) -> np.ndarray:
    """(M, 3) grid nodes just inside obstacles (-spacing < distance <= 0), thinned evenly;
    the bounds walls (which the field counts as obstacle) are left out."""
    grid = np.asarray(field.grid)
    h = np.asarray(field.spacing, float)
    shell = (grid <= 0.0) & (grid > -float(h.max()))
    pts = np.asarray(field.lo) + np.argwhere(shell) * h
    inner = np.all((pts > lo + 1.5 * h) & (pts < hi - 1.5 * h), axis=1)
    pts = pts[inner]
    if len(pts) > max_points:
        pts = pts[np.linspace(0, len(pts) - 1, max_points).astype(int)]
    return pts


class RouteRenderer:
    """Draws one task: call with the route's centre-line points (and lead-out)."""

    def __init__(self, task: RoutingTask, field: Any, width: int = 640, height: int = 480) -> None:
        self.task = task
        self.width, self.height = width, height
        self._obstacles = obstacle_surface_points(field, task.bounds_lo, task.bounds_hi)

    def __call__(self, route: np.ndarray, lead_out: np.ndarray | None = None) -> np.ndarray:
        """(height, width, 3) uint8 image of ``route`` (M, 3) mm."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        dpi = 100
        fig = Figure(figsize=(self.width / dpi, self.height / dpi), dpi=dpi)
        canvas = FigureCanvasAgg(fig)
        ax = fig.add_subplot(projection="3d")
        task = self.task
        ob = self._obstacles
        if len(ob):
            ax.scatter(ob[:, 0], ob[:, 1], ob[:, 2], s=2, c="0.55", alpha=0.4, depthshade=False)
        for pos, direction, color in (
            (task.start_position, task.start_frame[0], "tab:green"),
            (task.target_position, -task.target_tangent, "tab:red"),
        ):
            tip = pos + PORT_ARROW_MM * direction
            ax.plot(*np.stack([pos, tip]).T, color=color, lw=3)
        if len(route):
            ax.plot(*np.asarray(route).T, color="tab:blue", lw=2)
        if lead_out is not None and len(lead_out):
            ax.plot(*np.asarray(lead_out).T, color="tab:blue", lw=2, ls="--")
        lo, hi = task.bounds_lo, task.bounds_hi
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
        ax.set_box_aspect(tuple(hi - lo))
        ax.set_axis_off()
        fig.subplots_adjust(0, 0, 1, 1)
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()
