"""The report page: one self-contained HTML file with interactive plotly figures.

plotly.js is inlined once in the page head; every figure is a ``<div>`` rendered with
``plotly.io.to_html(include_plotlyjs=False, full_html=False)`` and a fixed id, so the page
works offline and the same input gives the same bytes. The page keeps to the window's
width: a short summary table, the other metrics behind a ``<details>`` toggle, figures
that resize with the window (:data:`CSS`).
"""

from __future__ import annotations

import html
from collections.abc import Mapping, Sequence

import plotly.graph_objects as go
import plotly.io as pio
from plotly.offline import get_plotlyjs

from fpro.manufacturing.params import BendLimits
from fpro.manufacturing.program import MachineProgram
from fpro.report.interactive import (
    layout_figure,
    learning_figure,
    profile_figure,
    program_figure,
)
from fpro.report.model import PairGap, PipeReport, Progress, file_stem
from fpro.report.tables import delivered, details_table, gap_table, summary_table
from fpro.scene import Scene

_CONFIG = {"displaylogo": False, "responsive": True}
#: The style of every fpro HTML page (report, bench): at most 1400 px wide, tables that wrap.
CSS = """
body { font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 1400px;
       padding: 0 1em; color: #222; box-sizing: border-box; }
h1 { margin-bottom: 0.2em; } h2 { margin-top: 1.6em; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; font-size: 0.95em; max-width: 100%; }
th, td { border: 1px solid #ccc; padding: 0.3em 0.6em; text-align: right; }
th { background: #f3f3f3; } td:first-child, th:first-child { text-align: left; }
th[title] { text-decoration: underline dotted; cursor: help; }
td.yes { color: #1a7f37; font-weight: bold; } td.no { color: #c62828; font-weight: bold; }
table.details { font-size: 0.85em; table-layout: fixed; width: 100%; }
table.details td { overflow-wrap: anywhere; vertical-align: top; }
details { margin-top: 0.8em; } summary { cursor: pointer; color: #444; }
.note { color: #555; font-size: 0.9em; } img { max-width: 100%; }
"""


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


def _links(label: str, files: Sequence[str], attribute: str = "") -> str:
    """A note paragraph ``label: <links to files>.`` ("" for no files), each link with
    ``attribute`` (e.g. ``" download"``)."""
    if not files:
        return ""
    links = ", ".join(f'<a href="{html.escape(f)}"{attribute}>{html.escape(f)}</a>'
                      for f in files)  # fmt: skip
    return f'<p class="note">{label}: {links}.</p>'


def render_html(pipes: Sequence[PipeReport], scene: Scene | None, limits: BendLimits,
                progress: Mapping[str, Progress], title: str, colours: Mapping[str, str],
                figure_files: Sequence[str] = (), downloads: Sequence[str] = (),
                gaps: Sequence[PairGap] = ()) -> str:
    """The whole page as a string (nothing is written here); ``downloads`` are linked
    under the summary, a layout's ``gaps`` tabled under its 3D view."""
    count = sum(bool(delivered(p.metrics or {})) for p in pipes)
    where = f"scene <b>{html.escape(scene.name)}</b>, " if scene is not None else ""
    parts = [
        "<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{html.escape(title)}</title>", f"<style>{CSS}</style>",
        "<script>window.PlotlyConfig = {MathJaxConfig: 'local'};</script>",
        f"<script>{get_plotlyjs()}</script>", "</head>", "<body>",
        f"<h1>{html.escape(title)}</h1>",
        f'<p class="note">{where}{len(pipes)} pipe(s), {count} delivered.</p>',
        "<h2>Summary</h2>", summary_table(pipes),
        '<p class="note">Delivered: closed on the target port and collision-free. PL: pipe '
        "length; reference: the lattice search's shortest route between the ports. MVR: "
        "manufacturability violation rate. End error: distance and angle between the pipe's "
        "end and the target port. Hover a header for its definition.</p>",
        details_table(pipes),
        _links("Downloads", downloads, " download"),
        "<h2>Layout (true scale)</h2>",
        _div(layout_figure(pipes, colours, scene), "fpro-layout"),
        gap_table(gaps),
        "<h2>Curvature and torsion (Fig. 7–8)</h2>",
        _div(profile_figure(pipes, limits, colours), "fpro-profiles"),
        f'<p class="note">One panel per pipe: κ(s) solid, τ(s) dash-dotted, Hermite nodes as '
        f"dots. Shaded between dashed lines: the curvature Eq. 19 allows at the pipe's torsion "
        f"(R<sub>min</sub> = {limits.R_min_mm:g} mm); dotted: |τ| ≤ 1/(2 R<sub>min</sub>).</p>",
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
        parts.append(_div(learning_figure(pipes, progress, colours), "fpro-learning"))
    else:
        parts.append('<p class="note">No training logs.</p>')
    parts.append(_links("PNG figures beside this file", figure_files))
    parts += ["</body>", "</html>", ""]
    return "\n".join(parts)
