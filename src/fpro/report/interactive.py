"""The report's interactive figures (plotly): layout in 3D, κ/τ small multiples, die
program, learning curves.

Arrays go in as float32 (plotly encodes them as base64 typed arrays), which keeps the
8-pipe aeroengine report near the size of plotly.js itself. Colours are
:mod:`fpro.report.palette`'s, as in the PNGs; 3D scenes are at true scale
(:func:`true_scale_scene`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from fpro.manufacturing.axes import AXES
from fpro.manufacturing.params import BendLimits
from fpro.manufacturing.program import MachineProgram
from fpro.report.model import (
    CURVE_PANELS,
    TUBE_SECTIONS,
    PipeReport,
    Progress,
    curve_panels,
    success_target,
    tube_spacing,
)
from fpro.report.obstacles import obstacle_meshes, port_cones
from fpro.report.palette import (
    LIMIT_COLOUR,
    LIMIT_WIDTH,
    OBSTACLE_COLOUR,
    OBSTACLE_OPACITY,
    PORT_COLOUR,
)
from fpro.report.profiles import grid_shape, profile
from fpro.scene import Scene

#: Colour of each die axis (same in position and velocity panels).
AXIS_COLOURS = {"x": "#1f77b4", "y": "#ff7f0e", "a": "#2ca02c", "b": "#d62728",
                "z": "#9467bd"}
#: Die-program panels (Fig. 10a): (title, axes, unit); top row positions, bottom velocities.
PROGRAM_PANELS = (
    ("die translation X, Y", ("x", "y"), "mm"),
    ("die rotation A, B", ("a", "b"), "°"),
    ("pusher feed Z", ("z",), "mm"),
)
#: The die program is drawn from at most this many of its samples (it has one per mm).
MAX_PROGRAM_POINTS = 800
#: κ/τ small multiples: height of a row of panels, gap between rows (room for the axis
#: title and the next row's pipe name), top and bottom margins, px.
PROFILE_ROW_PX = 240
PROFILE_GAP_PX = 85
PROFILE_MARGIN_PX = 130
#: Camera of every 3D view (plotly's ``scene.camera.eye``, in units of the box): far
#: enough that the whole box stays in view at any window shape.
CAMERA_EYE = {"x": 1.3, "y": -1.5, "z": 0.85}
_LIMIT_LINE = {"dash": "dash", "color": LIMIT_COLOUR, "width": LIMIT_WIDTH}
_LIMIT_FILL = "rgba(85, 85, 85, 0.12)"


def f32(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float32)


def mesh3d(mesh, **kwargs) -> go.Mesh3d:
    """A trimesh as a plotly Mesh3d (float32 vertices, uint16 faces where they fit)."""
    v = f32(mesh.vertices)
    f = np.ascontiguousarray(mesh.faces, dtype=np.uint16 if len(v) <= 65536 else np.uint32)
    return go.Mesh3d(x=v[:, 0], y=v[:, 1], z=v[:, 2], i=f[:, 0], j=f[:, 1], k=f[:, 2],
                     **kwargs)


def true_scale_scene(lo: np.ndarray, hi: np.ndarray) -> dict:
    """A plotly ``scene`` layout over the box ``lo``…``hi`` (mm) with one millimetre as long
    on every axis: fixed ranges and aspect ratios proportional to them (``aspectmode:
    'data'`` would scale to the data drawn, not to the ranges)."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    size = hi - lo
    scene: dict = {"aspectmode": "manual",
                   "aspectratio": dict(zip("xyz", (size / size.max()).tolist(), strict=True))}
    for a, axis in enumerate("xyz"):
        scene[f"{axis}axis"] = {"title": f"{axis} (mm)", "range": [float(lo[a]), float(hi[a])]}
    scene["camera"] = {"eye": dict(CAMERA_EYE)}
    return scene


def layout_figure(pipes: Sequence[PipeReport], colours: Mapping[str, str],
                  scene: Scene | None) -> go.Figure:
    """The scene in 3D at true scale: obstacles semi-transparent, port cones (pointing out
    of the part, into free space), one tube per pipe (legend toggles each)."""
    fig = go.Figure()
    if scene is not None:
        for i, (name, mesh) in enumerate(obstacle_meshes(scene)):
            fig.add_trace(mesh3d(mesh, name="obstacles", legendgroup="obstacles",
                                 showlegend=i == 0, color=OBSTACLE_COLOUR,
                                 opacity=OBSTACLE_OPACITY, hovertext=name, hoverinfo="text"))
        cones = port_cones(scene)
        for i, (name, mesh) in enumerate(cones):
            fig.add_trace(mesh3d(mesh, name="ports", legendgroup="ports", showlegend=i == 0,
                                 color=PORT_COLOUR, hovertext=f"port {name}",
                                 hoverinfo="text"))
    for pipe in pipes:
        mesh = pipe.path.to_mesh(tube_spacing(pipe.path), TUBE_SECTIONS)
        fig.add_trace(mesh3d(mesh, name=pipe.name, legendgroup=pipe.name, showlegend=True,
                             color=colours[pipe.name], flatshading=False,
                             hovertext=f"{pipe.name} ({pipe.path.length:.1f} mm)",
                             hoverinfo="text"))
    lo, hi = scene.bounds if scene is not None else _pipes_box(pipes)
    fig.update_layout(height=720, margin={"l": 0, "r": 0, "t": 30, "b": 0},
                      scene=true_scale_scene(lo, hi), legend={"itemsizing": "constant"})
    return fig


def _pipes_box(pipes: Sequence[PipeReport]) -> tuple[np.ndarray, np.ndarray]:
    pts = np.concatenate([p.path.sample(tube_spacing(p.path)).xyz for p in pipes])
    pad = max(p.path.diameter for p in pipes)
    return pts.min(axis=0) - pad, pts.max(axis=0) + pad


def profile_figure(pipes: Sequence[PipeReport], limits: BendLimits,
                   colours: Mapping[str, str]) -> go.Figure:
    """One panel per pipe (Fig. 7-8): κ(s) solid, τ(s) dash-dotted, nodes marked, the κ
    range of Eq. (19) at the pipe's τ(s) shaded between dashed lines, |τ| ≤ 1/(2 R_min)
    dotted; every panel on the same κ, τ scale."""
    rows, cols = grid_shape(len(pipes))
    height = PROFILE_ROW_PX * rows + PROFILE_MARGIN_PX
    fig = make_subplots(rows=rows, cols=cols, shared_yaxes="all", horizontal_spacing=0.03,
                        vertical_spacing=min(PROFILE_GAP_PX / height, 0.9 / max(rows - 1, 1)),
                        subplot_titles=[p.name for p in pipes])
    for i, pipe in enumerate(pipes):
        row, col = divmod(i, cols)
        at = {"row": row + 1, "col": col + 1}
        prof, colour, first = profile(pipe.path, limits), colours[pipe.name], i == 0
        s = f32(prof.s)
        fig.add_trace(go.Scatter(x=s, y=f32(prof.kappa_low), mode="lines", line=_LIMIT_LINE,
                                 name="Eq. 19: κ allowed at τ(s)", legendgroup="limit",
                                 showlegend=False, hoverinfo="skip"), **at)
        fig.add_trace(go.Scatter(x=s, y=f32(prof.kappa_high), mode="lines", line=_LIMIT_LINE,
                                 fill="tonexty", fillcolor=_LIMIT_FILL,
                                 name="Eq. 19: κ allowed at τ(s)", legendgroup="limit",
                                 showlegend=first, hoverinfo="skip"), **at)
        for bound in (-prof.tau_max, prof.tau_max):
            fig.add_hline(y=bound, line={**_LIMIT_LINE, "dash": "dot"}, **at)
        fig.add_trace(go.Scatter(x=s, y=f32(prof.kappa), mode="lines", name=f"{pipe.name} κ",
                                 legendgroup=pipe.name, showlegend=False,
                                 line={"color": colour, "width": 2}), **at)
        fig.add_trace(go.Scatter(x=s, y=f32(prof.tau), mode="lines", name=f"{pipe.name} τ",
                                 legendgroup=pipe.name, showlegend=False,
                                 line={"color": colour, "width": 1.5, "dash": "dashdot"}), **at)
        fig.add_trace(go.Scatter(
            x=f32(np.concatenate([prof.nodes_s, prof.nodes_s])),
            y=f32(np.concatenate([prof.nodes_kappa, prof.nodes_tau])), mode="markers",
            name=f"{pipe.name} nodes", legendgroup=pipe.name, showlegend=False,
            marker={"color": colour, "size": 5}), **at)
        fig.update_xaxes(title_text="s (mm)", title_standoff=4, **at)
    for row in range(1, rows + 1):
        fig.update_yaxes(title_text="κ, τ (1/mm)", row=row, col=1)
    for i, annotation in enumerate(fig.layout.annotations[:len(pipes)]):
        annotation.font = {"color": colours[pipes[i].name], "size": 14}
    fig.update_layout(height=height, margin={"t": 80, "b": 50},
                      legend={"orientation": "h", "yref": "container", "y": 1.0,
                              "yanchor": "top", "x": 0.0, "xanchor": "left"})
    return fig


def _thin(n: int) -> np.ndarray:
    """Indices of at most MAX_PROGRAM_POINTS evenly spread samples, first and last kept."""
    return np.unique(np.linspace(0, n - 1, min(n, MAX_PROGRAM_POINTS)).round().astype(np.int64))


def program_figure(program: MachineProgram) -> go.Figure:
    """Die axis positions (top) and velocities (bottom) over time (Fig. 10a)."""
    titles = [f"{title} ({unit})" for title, _, unit in PROGRAM_PANELS]
    titles += [f"{title}: velocity ({unit}/s)" for title, _, unit in PROGRAM_PANELS]
    fig = make_subplots(rows=2, cols=len(PROGRAM_PANELS), shared_xaxes=True,
                        subplot_titles=titles, vertical_spacing=0.12)
    keep = _thin(program.t.size)
    t, pos = f32(program.t[keep]), program.positions
    for col, (_, axes, _) in enumerate(PROGRAM_PANELS, start=1):
        for axis in axes:
            factor, label = AXES[axis][2], axis.upper()
            style = {"legendgroup": label, "line": {"color": AXIS_COLOURS[axis]}}
            fig.add_trace(go.Scatter(x=t, y=f32(factor * pos[axis][keep]), name=label, **style),
                          row=1, col=col)
            fig.add_trace(go.Scatter(x=t, y=f32(factor * program.velocity[axis][keep]),
                                     name=f"v{label}", showlegend=False, **style),
                          row=2, col=col)
        fig.update_xaxes(title_text="time t (s)", row=2, col=col)
    fig.update_layout(height=560, margin={"t": 50})
    return fig


def learning_figure(pipes: Sequence[PipeReport], progress: Mapping[str, Progress],
                    colours: Mapping[str, str]) -> go.Figure:
    """Learning curves over environment steps (Fig. 9a), evaluation return dotted; success
    rate once some episode succeeded; best l_align on a log scale with ε_final dashed."""
    panels = curve_panels(progress)
    fig = make_subplots(rows=1, cols=len(panels),
                        subplot_titles=[CURVE_PANELS[c].title for c in panels])
    for pipe in pipes:
        log = progress.get(pipe.name)
        if log is None:
            continue
        steps, colour = f32(log.columns["steps"]), colours[pipe.name]
        for col, column in enumerate(panels, start=1):
            if column in log.columns:
                fig.add_trace(go.Scatter(x=steps, y=f32(log.columns[column]), mode="lines",
                                         name=pipe.name, legendgroup=pipe.name,
                                         showlegend=col == 1, line={"color": colour}),
                              row=1, col=col)
            if column == "mean_return" and "eval_return" in log.columns:
                fig.add_trace(go.Scatter(x=steps, y=f32(log.columns["eval_return"]),
                                         mode="lines", name=f"{pipe.name} (evaluation)",
                                         legendgroup=pipe.name, showlegend=False,
                                         line={"color": colour, "dash": "dot"}),
                              row=1, col=col)
    for col, column in enumerate(panels, start=1):
        panel = CURVE_PANELS[column]
        fig.update_xaxes(title_text="environment steps", row=1, col=col)
        fig.update_yaxes(title_text=panel.label, type="log" if panel.log else "linear",
                         row=1, col=col)
        if column == "best_l_align":  # a trace, not a shape: it gets a legend entry
            target, span = success_target(), _steps_span(progress)
            fig.add_trace(go.Scatter(x=span, y=[target, target], mode="lines",
                                     line=_LIMIT_LINE, name=f"ε_final = {target:g} (success)",
                                     hoverinfo="name"), row=1, col=col)
    fig.update_layout(height=430, margin={"t": 50})
    return fig


def _steps_span(progress: Mapping[str, Progress]) -> list[float]:
    steps = np.concatenate([log.columns["steps"] for log in progress.values()])
    return [float(np.nanmin(steps)), float(np.nanmax(steps))]
