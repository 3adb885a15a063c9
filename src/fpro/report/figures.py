"""PNG figures of a report for documents (matplotlib, Agg, no pyplot state).

``layout.png`` (the scene and the routed tubes, Fig. 6), ``curvature_torsion.png``
(Fig. 7-8), ``learning_curves.png`` (Fig. 9). The die-axis figure of each pipe (Fig. 10a)
is the manufacturing module's :func:`fpro.manufacturing.plot.render_program_png`.
Every function returns the PNG bytes, so the caller can validate everything before writing.
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import EngFormatter
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from fpro.manufacturing.params import BendLimits
from fpro.report.model import (
    TUBE_SECTIONS,
    PipeReport,
    Progress,
    pipe_colour,
    profile_samples,
    tube_spacing,
)
from fpro.report.obstacles import obstacle_meshes, port_cones
from fpro.scene import Scene

DPI = 120
OBSTACLE_RGBA = (0.55, 0.58, 0.62, 0.10)
PORT_RGBA = (0.15, 0.15, 0.15, 0.9)
LIMIT_STYLE = {"color": "0.35", "linestyle": "--", "linewidth": 1.0}
#: Learning-curve panels: column -> (title, y label).
CURVE_PANELS: dict[str, tuple[str, str]] = {
    "mean_return": ("mean return (Fig. 9a)", "return"),
    "success_rate": ("success rate", "fraction of episodes"),
    "best_l_align": ("best l_align", "l_align"),
}


def _png(fig: Figure) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI)
    return buf.getvalue()


def layout_png(pipes: Sequence[PipeReport], scene: Scene | None = None) -> bytes:
    """3D view of the tubes (one colour per pipe) among light obstacles and port cones."""
    fig = Figure(figsize=(10.0, 7.5), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    polys, colours = [], []

    def add(mesh, rgba) -> None:
        polys.append(np.asarray(mesh.vertices)[np.asarray(mesh.faces)])
        colours.append(np.broadcast_to(rgba, (len(mesh.faces), 4)))

    if scene is not None:
        for _, mesh in obstacle_meshes(scene):
            add(mesh, OBSTACLE_RGBA)
        for _, mesh in port_cones(scene):
            add(mesh, PORT_RGBA)
    handles = []
    for i, pipe in enumerate(pipes):
        colour = pipe_colour(i)
        rgba = (*_rgb(colour), 1.0)
        add(pipe.path.to_mesh(tube_spacing(pipe.path), TUBE_SECTIONS), rgba)
        handles.append(Line2D([], [], color=colour, linewidth=4, label=pipe.name))
    # One collection, so tubes and obstacles are depth-sorted together.
    ax.add_collection3d(Poly3DCollection(np.concatenate(polys), facecolors=np.concatenate(colours),
                                         linewidths=0.0, shade=True))
    lo, hi = _extent(pipes, scene)
    ax.set(xlim=(lo[0], hi[0]), ylim=(lo[1], hi[1]), zlim=(lo[2], hi[2]),
           xlabel="x (mm)", ylabel="y (mm)", zlabel="z (mm)")
    ax.set_box_aspect(tuple(hi - lo))
    ax.view_init(elev=22, azim=-60)
    ax.legend(handles=handles, loc="upper left", fontsize="small")
    ax.set_title(f"{scene.name}: routed pipes" if scene is not None else "routed pipes")
    return _png(fig)


def _rgb(colour: str) -> tuple[float, float, float]:
    return tuple(int(colour[k:k + 2], 16) / 255 for k in (1, 3, 5))  # type: ignore[return-value]


def _extent(pipes: Sequence[PipeReport], scene: Scene | None) -> tuple[np.ndarray, np.ndarray]:
    """The scene bounds, or the box around the pipes (padded by a diameter)."""
    if scene is not None:
        return scene.bounds
    pts = np.concatenate([p.path.sample(tube_spacing(p.path)).xyz for p in pipes])
    pad = max(p.path.diameter for p in pipes)
    return pts.min(axis=0) - pad, pts.max(axis=0) + pad


def curvature_torsion_png(pipes: Sequence[PipeReport], limits: BendLimits) -> bytes:
    """κ(s) and τ(s) of each pipe (one row per pipe; Fig. 7-8), node values marked, the
    node ranges of Eq. (20) dashed."""
    n = len(pipes)
    height = 0.9 + 2.3 * n
    fig = Figure(figsize=(11.0, height))  # fixed margins: constrained layout costs seconds here
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.75 / height, top=1 - 0.4 / height,
                        wspace=0.22, hspace=0.55)
    grid = fig.subplots(n, 2, squeeze=False)
    for i, pipe in enumerate(pipes):
        smp, colour = profile_samples(pipe.path), pipe_colour(i)
        for col, (values, nodes, bounds, symbol) in enumerate((
            (smp.kappa, pipe.path.nodes_kappa, limits.kappa_range, "κ"),
            (smp.tau, pipe.path.nodes_tau, limits.tau_range, "τ"),
        )):
            ax = grid[i, col]
            ax.plot(smp.s, values, color=colour, linewidth=1.5)
            ax.plot(pipe.path.nodes_s, nodes, "o", color=colour, markersize=3.5)
            for bound in bounds:
                ax.axhline(bound, **LIMIT_STYLE)
            ax.set_title(f"{pipe.name}: {'curvature' if col == 0 else 'torsion'} {symbol}(s)",
                         fontsize="medium")
            ax.set_ylabel(f"{symbol} (1/mm)")
            ax.grid(True, alpha=0.3)
            if i == n - 1:
                ax.set_xlabel("arc length s (mm)")
    grid[0, 0].legend(handles=[Line2D([], [], label="limits (Eq. 20)", **LIMIT_STYLE),
                               Line2D([], [], marker="o", linestyle="none", color="0.3",
                                      label="Hermite nodes")], fontsize="small", loc="best")
    return _png(fig)


def learning_curves_png(pipes: Sequence[PipeReport], progress: Mapping[str, Progress]) -> bytes:
    """Learning curves over training steps (Fig. 9a): mean return (evaluation return dotted),
    and success rate and best l_align where the logs have them."""
    panels = [c for c in CURVE_PANELS
              if any(c in log.columns for log in progress.values())]
    fig = Figure(figsize=(4.6 * len(panels), 4.2), layout="constrained")
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for i, pipe in enumerate(pipes):
        log = progress.get(pipe.name)
        if log is None:
            continue
        colour, steps = pipe_colour(i), log.columns["steps"]
        for ax, column in zip(axes, panels, strict=True):
            if column in log.columns:
                ax.plot(steps, log.columns[column], color=colour, label=pipe.name)
            if column == "mean_return" and "eval_return" in log.columns:
                ax.plot(steps, log.columns["eval_return"], color=colour, linestyle=":")
    for ax, column in zip(axes, panels, strict=True):
        title, ylabel = CURVE_PANELS[column]
        ax.set(title=title, xlabel="environment steps", ylabel=ylabel)
        ax.xaxis.set_major_formatter(EngFormatter(sep=""))  # 200k, 4M
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize="small", loc="best")
    if any("eval_return" in log.columns for log in progress.values()):
        axes[0].text(0.99, 0.01, "dotted: deterministic evaluation", fontsize="x-small",
                     ha="right", va="bottom", transform=axes[0].transAxes)
    return _png(fig)

