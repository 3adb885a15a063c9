"""PNG figures of a report for documents (matplotlib, Agg, no pyplot state).

``layout.png`` (the scene and the routed tubes at true scale, Fig. 6),
``curvature_torsion.png`` (one panel per pipe with the Eq. 19 limit, Fig. 7-8),
``learning_curves.png`` (Fig. 9). The die-axis figure of each pipe (Fig. 10a) is the
manufacturing module's :func:`fpro.manufacturing.plot.render_program_png`. Colours and
line styles are :mod:`fpro.report.palette`'s, as in the HTML page. Every function returns
the PNG bytes, so the caller can validate everything before writing.
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence

import numpy as np
import trimesh
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import EngFormatter
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from fpro.manufacturing.params import BendLimits
from fpro.report.model import (
    CURVE_PANELS,
    TUBE_SECTIONS,
    PipeReport,
    Progress,
    curve_panels,
    success_target,
    tube_spacing,
)
from fpro.report.obstacles import SECTIONS, obstacle_meshes, port_cones
from fpro.report.palette import (
    DPI,
    LIMIT_COLOUR,
    LIMIT_STYLE,
    OBSTACLE_COLOUR,
    OBSTACLE_PNG_ALPHA,
    PORT_COLOUR,
    rgba,
)
from fpro.report.profiles import grid_shape, profile
from fpro.scene import Scene

#: Dotted line of the torsion bound |τ| ≤ 1/(2 R_min) (Eq. 19).
TAU_LIMIT_STYLE = {**LIMIT_STYLE, "linestyle": ":"}
#: A 3D line of :func:`render_layout`: (label, (n, 3) points, colour, dashed).
Line3D = tuple[str, np.ndarray, str, bool]


def png_bytes(fig: Figure) -> bytes:
    """The figure as PNG bytes at :data:`~fpro.report.palette.DPI`."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI)
    return buf.getvalue()


def true_scale(ax, lo: np.ndarray, hi: np.ndarray) -> None:
    """Axis limits ``lo``…``hi`` (mm) with one millimetre as long on every axis."""
    ax.set(xlim=(lo[0], hi[0]), ylim=(lo[1], hi[1]), zlim=(lo[2], hi[2]),
           xlabel="x (mm)", ylabel="y (mm)", zlabel="z (mm)")
    ax.set_box_aspect(tuple(np.asarray(hi, dtype=float) - np.asarray(lo, dtype=float)))


def render_layout(scene: Scene | None, tubes: Sequence[tuple[str, trimesh.Trimesh, str]] = (),
                  lines: Sequence[Line3D] = (), title: str = "routed pipes", *,
                  extent: tuple[np.ndarray, np.ndarray] | None = None,
                  sections: int = SECTIONS) -> bytes:
    """The scene at true scale: light obstacles, port cones, solid ``tubes`` and centre
    ``lines`` (label, mesh or points, colour), a legend entry per label. ``extent`` defaults
    to the scene's bounds."""
    fig = Figure(figsize=(10.0, 7.5), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    polys, colours = [], []

    def add(mesh: trimesh.Trimesh, colour: tuple[float, ...]) -> None:
        polys.append(np.asarray(mesh.vertices)[np.asarray(mesh.faces)])
        colours.append(np.broadcast_to(colour, (len(mesh.faces), 4)))

    if scene is not None:
        for _, mesh in obstacle_meshes(scene, sections=sections):
            add(mesh, rgba(OBSTACLE_COLOUR, OBSTACLE_PNG_ALPHA))
        for _, mesh in port_cones(scene):
            add(mesh, rgba(PORT_COLOUR, 0.9))
    handles = []
    for label, mesh, colour in tubes:
        add(mesh, rgba(colour, 1.0))
        handles.append(Line2D([], [], color=colour, linewidth=4, label=label))
    if polys:  # one collection, so tubes and obstacles are depth-sorted together
        ax.add_collection3d(Poly3DCollection(np.concatenate(polys),
                                             facecolors=np.concatenate(colours),
                                             linewidths=0.0, shade=True))
    for label, xyz, colour, dashed in lines:
        ax.plot(*np.asarray(xyz).T, color=colour, linewidth=2.5,
                linestyle="--" if dashed else "-")
        handles.append(Line2D([], [], color=colour, linewidth=2.5,
                              linestyle="--" if dashed else "-", label=label))
    if extent is None:
        assert scene is not None, "an extent or a scene"
        extent = scene.bounds
    true_scale(ax, *extent)
    ax.view_init(elev=22, azim=-60)
    if handles:
        ax.legend(handles=handles, loc="upper left", fontsize="small")
    ax.set_title(title)
    return png_bytes(fig)


def layout_png(pipes: Sequence[PipeReport], colours: Mapping[str, str],
               scene: Scene | None = None) -> bytes:
    """3D view of the tubes (one colour per pipe) among light obstacles and port cones."""
    tubes = [(p.name, p.path.to_mesh(tube_spacing(p.path), TUBE_SECTIONS), colours[p.name])
             for p in pipes]
    title = f"{scene.name}: routed pipes (true scale)" if scene is not None else "routed pipes"
    return render_layout(scene, tubes, title=title,
                         extent=None if scene is not None else _pipes_extent(pipes))


def _pipes_extent(pipes: Sequence[PipeReport]) -> tuple[np.ndarray, np.ndarray]:
    """The box around the pipes, padded by a diameter."""
    pts = np.concatenate([p.path.sample(tube_spacing(p.path)).xyz for p in pipes])
    pad = max(p.path.diameter for p in pipes)
    return pts.min(axis=0) - pad, pts.max(axis=0) + pad


def curvature_torsion_png(pipes: Sequence[PipeReport], limits: BendLimits,
                          colours: Mapping[str, str]) -> bytes:
    """One panel per pipe (Fig. 7-8): κ(s) solid, τ(s) dash-dotted, nodes marked; the κ
    range Eq. (19) allows at the pipe's τ(s) shaded between dashed lines, |τ| ≤ 1/(2 R_min)
    dotted. All panels share the κ, τ axis."""
    rows, cols = grid_shape(len(pipes))
    width, height = 3.6 * cols + 0.6, 2.6 * rows + 1.0
    fig = Figure(figsize=(width, height))  # fixed margins: constrained layout costs seconds
    fig.subplots_adjust(left=0.75 / width, right=1 - 0.15 / width, bottom=0.55 / height,
                        top=1 - 0.75 / height, wspace=0.12, hspace=0.5)
    axes = fig.subplots(rows, cols, squeeze=False, sharey=True).ravel()
    for ax, pipe in zip(axes, pipes, strict=False):
        prof, colour = profile(pipe.path, limits), colours[pipe.name]
        ax.fill_between(prof.s, prof.kappa_low, prof.kappa_high, color=LIMIT_COLOUR,
                        alpha=0.12, linewidth=0.0)
        ax.plot(prof.s, prof.kappa_high, **LIMIT_STYLE)
        ax.plot(prof.s, prof.kappa_low, **LIMIT_STYLE)
        for bound in (-prof.tau_max, prof.tau_max):
            ax.axhline(bound, **TAU_LIMIT_STYLE)
        ax.plot(prof.s, prof.kappa, color=colour, linewidth=1.6)
        ax.plot(prof.s, prof.tau, color=colour, linewidth=1.2, linestyle="-.")
        ax.plot(prof.nodes_s, prof.nodes_kappa, "o", color=colour, markersize=3.0)
        ax.plot(prof.nodes_s, prof.nodes_tau, "s", color=colour, markersize=2.5)
        ax.set_title(pipe.name, fontsize="medium", color=colour, fontweight="bold")
        ax.grid(True, alpha=0.3)
        ax.set_xlabel("arc length s (mm)", fontsize="small")
    for ax in axes[len(pipes):]:
        ax.set_visible(False)
    for ax in axes[::cols]:
        ax.set_ylabel("κ, τ (1/mm)")
    fig.legend(handles=[
        Line2D([], [], color="0.2", linewidth=1.6, label="κ(s)"),
        Line2D([], [], color="0.2", linewidth=1.2, linestyle="-.", label="τ(s)"),
        Line2D([], [], label="Eq. 19: κ allowed at τ(s)", **LIMIT_STYLE),
        Line2D([], [], label="|τ| ≤ 1/(2 R_min)", **TAU_LIMIT_STYLE),
    ], loc="upper center", ncols=4, fontsize="small", frameon=False)
    return png_bytes(fig)


def learning_curves_png(pipes: Sequence[PipeReport], progress: Mapping[str, Progress],
                        colours: Mapping[str, str]) -> bytes:
    """Learning curves over training steps (Fig. 9a): mean return (evaluation return
    dotted), success rate once some episode succeeded, best l_align on a log scale with the
    success threshold ε_final dashed."""
    panels = curve_panels(progress)
    fig = Figure(figsize=(4.6 * len(panels), 4.2), layout="constrained")
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for pipe in pipes:
        log = progress.get(pipe.name)
        if log is None:
            continue
        colour, steps = colours[pipe.name], log.columns["steps"]
        for ax, column in zip(axes, panels, strict=True):
            if column in log.columns:
                ax.plot(steps, log.columns[column], color=colour, label=pipe.name)
            if column == "mean_return" and "eval_return" in log.columns:
                ax.plot(steps, log.columns["eval_return"], color=colour, linestyle=":")
    for ax, column in zip(axes, panels, strict=True):
        panel = CURVE_PANELS[column]
        ax.set(title=panel.title, xlabel="environment steps", ylabel=panel.label)
        if panel.log:
            ax.set_yscale("log")
        if column == "best_l_align":
            ax.axhline(success_target(), **LIMIT_STYLE)
            ax.text(0.99, success_target(), f" ε_final = {success_target():g}", fontsize="small",
                    color=LIMIT_COLOUR, ha="right", va="bottom", transform=ax.get_yaxis_transform())
        ax.xaxis.set_major_formatter(EngFormatter(sep=""))  # 200k, 4M
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize="small", loc="best")
    if any("eval_return" in log.columns for log in progress.values()):
        axes[0].text(0.99, 0.01, "dotted: deterministic evaluation", fontsize="x-small",
                     ha="right", va="bottom", transform=axes[0].transAxes)
    return png_bytes(fig)
