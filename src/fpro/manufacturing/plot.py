"""PNG of a machine program: axis trajectories and velocities over time (Fig. 10a)."""

from __future__ import annotations

import io
from typing import TYPE_CHECKING

from matplotlib.figure import Figure

from fpro.manufacturing.axes import AXES

if TYPE_CHECKING:
    from fpro.manufacturing.program import MachineProgram

#: Panels: (title, axes, unit) per column; top row positions, bottom row velocities.
_PANELS = (
    ("die translation", ("x", "y"), "mm"),
    ("die rotation", ("a", "b"), "deg"),
    ("pusher feed", ("z",), "mm"),
)
_DPI = 120


def render_program_png(program: MachineProgram) -> bytes:
    """Render the program's axis positions and velocities against time as PNG bytes."""
    fig = Figure(figsize=(13.0, 6.5), dpi=_DPI, layout="constrained")
    grid = fig.subplots(2, len(_PANELS), sharex=True)
    t, pos = program.t, program.positions
    for col, (title, axes, unit) in enumerate(_PANELS):
        top, bottom = grid[0, col], grid[1, col]
        for axis in axes:
            factor = AXES[axis][2]
            top.plot(t, factor * pos[axis], label=axis.upper())
            bottom.plot(t, factor * program.velocity[axis], label=f"v{axis.upper()}")
        top.set_title(title)
        top.set_ylabel(f"position ({unit})")
        bottom.set_ylabel(f"velocity ({unit}/s)")
        bottom.set_xlabel("time t (s)")
        for ax in (top, bottom):
            ax.ticklabel_format(axis="y", useOffset=False)
            ax.grid(True, alpha=0.3)
            ax.legend(loc="best", fontsize="small")
    p = program.params
    grid[1, -1].set_ylim(0.0, 1.25 * p.v_z_mm_s)  # constant feed: show it against zero
    fig.suptitle(
        f"{program.name or 'pipe'}: die program (k = {p.k:g}, A0 = {p.A0_mm:g} mm, "
        f"v_z = {p.v_z_mm_s:g} mm/s, {p.radius_form} radius, springback {program.springback:g},"
        f" MVR {program.report.mvr_percent:.2f} %)"
    )
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()
