"""The report page: one self-contained HTML file with interactive plotly figures.

plotly.js is inlined once in the page head; every figure is a ``<div>`` rendered with
``plotly.io.to_html(include_plotlyjs=False, full_html=False)`` and a fixed id, so the page
works offline and the same input gives the same bytes. Arrays go in as float32 (plotly
encodes them as base64 typed arrays), which keeps the 8-pipe aeroengine report near the
size of plotly.js itself.
"""

from __future__ import annotations

import html
from collections.abc import Mapping, Sequence

import numpy as np
import plotly.graph_objects as go
import plotly.io as pio
from plotly.offline import get_plotlyjs
from plotly.subplots import make_subplots

from fpro.manufacturing.params import BendLimits
from fpro.manufacturing.program import AXES, MachineProgram
from fpro.report.figures import CURVE_PANELS
from fpro.report.model import (
    TUBE_SECTIONS,
    PipeReport,
    Progress,
    file_stem,
    format_metric,
    metric_columns,
    pipe_colour,
    profile_samples,
    tube_spacing,
)
from fpro.report.obstacles import obstacle_meshes, port_cones
from fpro.scene import Scene

OBSTACLE_COLOUR = "#8c96a0"
OBSTACLE_OPACITY = 0.18
PORT_COLOUR = "#333333"
LIMIT_COLOUR = "#555555"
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
_CONFIG = {"displaylogo": False, "responsive": True}
_CSS = """
body { font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 1400px;
       padding: 0 1em; color: #222; }
h1 { margin-bottom: 0.2em; } h2 { margin-top: 1.6em; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; font-size: 0.95em; }
th, td { border: 1px solid #ccc; padding: 0.3em 0.6em; text-align: right; }
th { background: #f3f3f3; } td:first-child, th:first-child { text-align: left; }
td.yes { color: #1a7f37; font-weight: bold; } td.no { color: #c62828; font-weight: bold; }
.note { color: #555; font-size: 0.9em; }
"""


def _f32(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float32)


def _mesh3d(mesh, **kwargs) -> go.Mesh3d:
    v = _f32(mesh.vertices)
    f = np.ascontiguousarray(mesh.faces, dtype=np.uint16 if len(v) <= 65536 else np.uint32)
    return go.Mesh3d(x=v[:, 0], y=v[:, 1], z=v[:, 2], i=f[:, 0], j=f[:, 1], k=f[:, 2],
                     **kwargs)


def layout_figure(pipes: Sequence[PipeReport], scene: Scene | None) -> go.Figure:
    """The scene in 3D: obstacles semi-transparent, port cones (pointing out of the part,
    into free space), one tube per pipe (legend toggles each)."""
    fig = go.Figure()
    if scene is not None:
        for i, (name, mesh) in enumerate(obstacle_meshes(scene)):
            fig.add_trace(_mesh3d(mesh, name="obstacles", legendgroup="obstacles",
                                  showlegend=i == 0, color=OBSTACLE_COLOUR,
                                  opacity=OBSTACLE_OPACITY, hovertext=name, hoverinfo="text"))
        cones = port_cones(scene)
        for i, (name, mesh) in enumerate(cones):
            fig.add_trace(_mesh3d(mesh, name="ports", legendgroup="ports", showlegend=i == 0,
                                  color=PORT_COLOUR, hovertext=f"port {name}",
                                  hoverinfo="text"))
        if cones:
            pos = _f32([p.position for p in scene.ports.values()])
            fig.add_trace(go.Scatter3d(
                x=pos[:, 0], y=pos[:, 1], z=pos[:, 2], mode="markers", name="ports",
                legendgroup="ports", showlegend=False, marker={"size": 3, "color": PORT_COLOUR},
                hovertext=[f"port {n}" for n in scene.ports], hoverinfo="text"))
    for i, pipe in enumerate(pipes):
        mesh = pipe.path.to_mesh(tube_spacing(pipe.path), TUBE_SECTIONS)
        fig.add_trace(_mesh3d(mesh, name=pipe.name, legendgroup=pipe.name, showlegend=True,
                              color=pipe_colour(i), flatshading=False,
                              hovertext=f"{pipe.name} ({pipe.path.length:.1f} mm)",
                              hoverinfo="text"))
    axes = {f"{a}axis": {"title": f"{a} (mm)"} for a in "xyz"}
    if scene is not None:
        lo, hi = scene.bounds
        for a, axis in enumerate("xyz"):
            axes[f"{axis}axis"]["range"] = [float(lo[a]), float(hi[a])]
    fig.update_layout(height=720, margin={"l": 0, "r": 0, "t": 30, "b": 0},
                      scene={"aspectmode": "data", **axes}, legend={"itemsizing": "constant"})
    return fig


def profile_figure(pipes: Sequence[PipeReport], limits: BendLimits) -> go.Figure:
    """κ(s) and τ(s) of every pipe (Fig. 7-8), Hermite nodes marked, Eq. (20) ranges dashed."""
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.08,
                        subplot_titles=("curvature κ(s)", "torsion τ(s)"))
    for i, pipe in enumerate(pipes):
        smp, colour, path = profile_samples(pipe.path), pipe_colour(i), pipe.path
        for row, (values, nodes) in enumerate(((smp.kappa, path.nodes_kappa),
                                               (smp.tau, path.nodes_tau)), start=1):
            fig.add_trace(go.Scatter(x=_f32(smp.s), y=_f32(values), mode="lines",
                                     name=pipe.name, legendgroup=pipe.name, showlegend=row == 1,
                                     line={"color": colour}), row=row, col=1)
            fig.add_trace(go.Scatter(x=_f32(path.nodes_s), y=_f32(nodes), mode="markers",
                                     name=f"{pipe.name} nodes", legendgroup=pipe.name,
                                     showlegend=False, marker={"color": colour, "size": 6}),
                          row=row, col=1)
    for row, bounds in ((1, limits.kappa_range), (2, limits.tau_range)):
        for bound in bounds:
            fig.add_hline(y=bound, line={"dash": "dash", "color": LIMIT_COLOUR, "width": 1},
                          row=row, col=1)
    fig.update_yaxes(title_text="κ (1/mm)", row=1, col=1)
    fig.update_yaxes(title_text="τ (1/mm)", row=2, col=1)
    fig.update_xaxes(title_text="arc length s (mm)", row=2, col=1)
    fig.update_layout(height=640, margin={"t": 40})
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
    t, pos = _f32(program.t[keep]), program.positions
    for col, (_, axes, _) in enumerate(PROGRAM_PANELS, start=1):
        for axis in axes:
            factor, label = AXES[axis][2], axis.upper()
            style = {"legendgroup": label, "line": {"color": AXIS_COLOURS[axis]}}
            fig.add_trace(go.Scatter(x=t, y=_f32(factor * pos[axis][keep]), name=label, **style),
                          row=1, col=col)
            fig.add_trace(go.Scatter(x=t, y=_f32(factor * program.velocity[axis][keep]),
                                     name=f"v{label}", showlegend=False, **style),
                          row=2, col=col)
        fig.update_xaxes(title_text="time t (s)", row=2, col=col)
    fig.update_layout(height=560, margin={"t": 50})
    return fig


def learning_figure(pipes: Sequence[PipeReport], progress: Mapping[str, Progress]) -> go.Figure:
    """Learning curves over environment steps (Fig. 9a), evaluation return dotted."""
    panels = [c for c in CURVE_PANELS if any(c in log.columns for log in progress.values())]
    fig = make_subplots(rows=1, cols=len(panels),
                        subplot_titles=[CURVE_PANELS[c][0] for c in panels])
    for i, pipe in enumerate(pipes):
        log = progress.get(pipe.name)
        if log is None:
            continue
        steps, colour = _f32(log.columns["steps"]), pipe_colour(i)
        for col, column in enumerate(panels, start=1):
            if column in log.columns:
                fig.add_trace(go.Scatter(x=steps, y=_f32(log.columns[column]), mode="lines",
                                         name=pipe.name, legendgroup=pipe.name,
                                         showlegend=col == 1, line={"color": colour}),
                              row=1, col=col)
            if column == "mean_return" and "eval_return" in log.columns:
                fig.add_trace(go.Scatter(x=steps, y=_f32(log.columns["eval_return"]),
                                         mode="lines", name=f"{pipe.name} (evaluation)",
                                         legendgroup=pipe.name, showlegend=False,
                                         line={"color": colour, "dash": "dot"}),
                              row=1, col=col)
    for col, column in enumerate(panels, start=1):
        fig.update_xaxes(title_text="environment steps", row=1, col=col)
        fig.update_yaxes(title_text=CURVE_PANELS[column][1], row=1, col=col)
    fig.update_layout(height=430, margin={"t": 50})
    return fig


def metrics_table(pipes: Sequence[PipeReport]) -> str:
    """The metrics as an HTML table, one row per pipe, units in the headers."""
    columns = metric_columns(pipes)
    head = "".join(f"<th>{html.escape(h)}</th>" for _, h, _ in [("", "pipe", ""), *columns])
    rows = []
    for pipe in pipes:
        metrics = pipe.metrics or {}
        cells = [f"<td>{html.escape(pipe.name)}</td>"]
        for key, _, spec in columns:
            value = metrics.get(key)
            cls = "" if not isinstance(value, bool | np.bool_) else (
                ' class="yes"' if value else ' class="no"')
            cells.append(f"<td{cls}>{html.escape(format_metric(value, spec))}</td>")
        rows.append(f"<tr>{''.join(cells)}</tr>")
    return f"<table>\n<tr>{head}</tr>\n" + "\n".join(rows) + "\n</table>"


def _div(fig: go.Figure, div_id: str) -> str:
    return pio.to_html(fig, config=_CONFIG, include_plotlyjs=False, full_html=False,
                       div_id=div_id)


def _program_summary(program: MachineProgram) -> str:
    peaks = program.peaks()["velocity"]
    text = ", ".join(f"{k.split('_')[0].upper()} {v:.3g} {k.split('_', 1)[1].replace('_', '/')}"
                     for k, v in peaks.items())
    ok = "✓" if program.manufacturable else "✗"
    return (f'<p class="note">t = {program.t[0]:.1f} … {program.t[-1]:.1f} s; peak |velocity|: '
            f"{html.escape(text)}; manufacturable {ok}, MVR {program.report.mvr_percent:.2f} %"
            "</p>")


def render_html(pipes: Sequence[PipeReport], scene: Scene | None, limits: BendLimits,
                progress: Mapping[str, Progress], title: str,
                figure_files: Sequence[str] = ()) -> str:
    """The whole page as a string (nothing is written here)."""
    closed = sum(bool((p.metrics or {}).get("closed")) for p in pipes)
    where = f"scene <b>{html.escape(scene.name)}</b>, " if scene is not None else ""
    parts = [
        "<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
        f"<title>{html.escape(title)}</title>", f"<style>{_CSS}</style>",
        "<script>window.PlotlyConfig = {MathJaxConfig: 'local'};</script>",
        f"<script>{get_plotlyjs()}</script>", "</head>", "<body>",
        f"<h1>{html.escape(title)}</h1>",
        f'<p class="note">{where}{len(pipes)} pipe(s), {closed} closed.</p>',
        "<h2>Metrics</h2>", metrics_table(pipes),
        '<p class="note">PL: pipe length; MVR: manufacturability violation rate; '
        "closed: the end meets the target port within the closure tolerance.</p>",
        "<h2>Layout</h2>", _div(layout_figure(pipes, scene), "fpro-layout"),
        "<h2>Curvature and torsion (Fig. 7–8)</h2>",
        _div(profile_figure(pipes, limits), "fpro-profiles"),
        "<h2>Die axes (Fig. 10a)</h2>",
    ]
    for pipe in pipes:
        parts.append(f"<h3>{html.escape(pipe.name)}</h3>")
        if pipe.program is None:
            parts.append('<p class="note">No machine program.</p>')
            continue
        parts.append(_program_summary(pipe.program))
        parts.append(_div(program_figure(pipe.program), f"fpro-die-{file_stem(pipe.name)}"))
    parts.append("<h2>Learning curves (Fig. 9)</h2>")
    if progress:
        parts.append(_div(learning_figure(pipes, progress), "fpro-learning"))
    else:
        parts.append('<p class="note">No training logs.</p>')
    if figure_files:
        links = ", ".join(f'<a href="{html.escape(f)}">{html.escape(f)}</a>' for f in figure_files)
        parts.append(f'<p class="note">PNG figures beside this file: {links}.</p>')
    parts += ["</body>", "</html>", ""]
    return "\n".join(parts)
