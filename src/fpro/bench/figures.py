"""The bench's figures (matplotlib PNGs, Agg, no pyplot state) and its one HTML page.

- ``layout_<method>.png``: the routes of one method among the obstacles (Fig. 6);
- ``curvature.png``, ``torsion.png``: kappa(s) and tau(s) per pipe, one line per method,
  the node ranges of Eq. (20) dashed (Fig. 7-8);
- ``learning_curves.png``: (a) mean training return over environment steps per method,
  averaged over pipes and seeds, (b) the best return per task (Fig. 9). Frenet methods only:
  the Cartesian routers learn on another MDP, so their returns do not compare.

Each route shown is the method's best seed on that pipe (ranked as FPRO's trainer ranks:
reached the port, then l_align, then PL). Pieces shared with ``fpro.report``: obstacle
meshes, the 3D layout renderer, colours, line styles, PNG resolution, the page style and
the training-log reader. Functions return bytes, so the caller
validates everything before writing.
"""

from __future__ import annotations

import base64
import html
import math
from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from fpro.bench import paper
from fpro.bench.tables import Table
from fpro.manufacturing.params import BendLimits
from fpro.methods.result import MethodResult
from fpro.report import read_progress
from fpro.report.figures import png_bytes, render_layout
from fpro.report.html import CSS
from fpro.report.palette import LIMIT_STYLE, pipe_colours, series_colour
from fpro.scene import Scene

#: Points of the common step grid the learning curves are interpolated on.
CURVE_POINTS = 60
#: Display meshes of obstacles: segments around round shapes (coarse: PNG only).
SECTIONS = 16
#: The kappa, tau axes show this many times the Eq. (20) range: the Cartesian routers'
#: spikes (orders of magnitude above it) would otherwise flatten every other profile.
PROFILE_ZOOM = 3.0


def _label(method: str) -> str:
    return paper.LABELS.get(method, method)


def _rank(r: MethodResult) -> tuple[float, float, float]:
    def low(x: object) -> float:
        value = math.inf if x is None else float(x)  # type: ignore[arg-type]
        return math.inf if math.isnan(value) else value

    return (-float(bool(r.metrics.get("success"))), low(r.metrics.get("l_align")),
            low(r.metrics.get("pl_mm")))  # fmt: skip


def best_runs(results: Sequence[MethodResult]) -> dict[tuple[str, str], MethodResult]:
    """Per (method, pipe), the run shown in the figures: its best seed."""
    best: dict[tuple[str, str], MethodResult] = {}
    for r in results:
        key = (r.method, r.pipe)
        if key not in best or _rank(r) < _rank(best[key]):
            best[key] = r
    return best


def _centre_line(r: MethodResult) -> np.ndarray:
    if r.xyz is not None:
        return np.asarray(r.xyz)
    assert r.path is not None, "a result has xyz or a path"
    return r.path.sample(1.0).xyz


def layout_png(runs: Sequence[MethodResult], scene: Scene, title: str) -> bytes:
    """3D view of one method's routes (one colour per pipe, as in ``fpro route``'s report)
    among light obstacles and port cones, at true scale (Fig. 6)."""
    colours = pipe_colours([r.pipe for r in runs], list(scene.tasks))
    lines = [(r.pipe, _centre_line(r), colours[r.pipe],
              not (bool(r.metrics.get("cfi")) and bool(r.metrics.get("success", True))))
             for r in runs]
    return render_layout(scene, lines=lines, title=f"{title} (dashed: collides or misses "
                         "the port)", sections=SECTIONS)


def profile_png(best: dict[tuple[str, str], MethodResult], methods: Sequence[str],
                pipes: Sequence[str], which: str, limits: BendLimits) -> bytes:
    """kappa(s) (``which="kappa"``, Fig. 7) or tau(s) (Fig. 8) per pipe, a line per method."""
    n = len(pipes)
    cols = 2 if n > 1 else 1
    rows = -(-n // cols)
    width, height = 6.0 * cols, 0.8 + 2.6 * rows
    fig = Figure(figsize=(width, height))  # fixed margins (inches): constrained layout is slow
    fig.subplots_adjust(left=0.8 / width, right=1 - 0.15 / width, bottom=0.6 / height,
                        top=1 - 0.5 / height, wspace=0.3, hspace=0.6)
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    bounds = limits.kappa_range if which == "kappa" else limits.tau_range
    symbol = "κ" if which == "kappa" else "τ"
    for ax, pipe in zip(axes, pipes, strict=False):
        for i, m in enumerate(methods):
            r = best.get((m, pipe))
            if r is None:
                continue
            ax.plot(r.s, r.kappa if which == "kappa" else r.tau, color=series_colour(i),
                    linewidth=1.2, label=_label(m))
        for b in bounds:
            ax.axhline(b, **LIMIT_STYLE)
        reach = PROFILE_ZOOM * max(abs(b) for b in bounds)
        low, high = ax.get_ylim()
        clipped = low < -reach or high > reach
        ax.set_ylim(max(low, -reach), min(high, reach))
        ax.set_title(f"{pipe}: {symbol}(s)" + (" (clipped)" if clipped else ""),
                     fontsize="medium")
        ax.set(xlabel="arc length s (mm)", ylabel=f"{symbol} (1/mm)")
        ax.grid(True, alpha=0.3)
    for ax in axes[n:]:
        ax.set_visible(False)
    axes[0].legend(fontsize="x-small", loc="best")
    return png_bytes(fig)


def _curve(progress_csv: object) -> tuple[np.ndarray, np.ndarray, float] | None:
    """(steps, mean_return, best return) of a training log, or None without one."""
    if progress_csv is None:
        return None
    log = read_progress(progress_csv)  # type: ignore[arg-type]
    steps, ret = log.columns["steps"], log.columns["mean_return"]
    ok = np.isfinite(ret)
    if not ok.any():
        return None
    best_col = log.columns.get("eval_return", ret)
    finite = best_col[np.isfinite(best_col)]
    best = float(finite.max()) if finite.size else float(ret[ok].max())
    return steps[ok], ret[ok], best


def learning_png(results: Sequence[MethodResult], methods: Sequence[str],
                 pipes: Sequence[str], budget: int) -> bytes | None:
    """Fig. 9: (a) mean return over steps per method, (b) best return per task; None when no
    Frenet method has a training log."""
    frenet = [m for m in methods if any(r.method == m and r.path is not None
                                        and r.progress_csv is not None for r in results)]
    if not frenet:
        return None
    grid = np.linspace(0.0, float(budget), CURVE_POINTS)
    fig = Figure(figsize=(13.0, 4.6), layout="constrained")
    ax_a, ax_b = fig.subplots(1, 2, width_ratios=(1.0, 1.3))
    width = 0.8 / len(frenet)
    for i, m in enumerate(frenet):
        curves, best_per_pipe = [], {}
        for r in results:
            if r.method != m:
                continue
            curve = _curve(r.progress_csv)
            if curve is None:
                continue
            steps, ret, best = curve
            curves.append(np.interp(grid, steps, ret, left=np.nan, right=ret[-1]))
            best_per_pipe[r.pipe] = max(best, best_per_pipe.get(r.pipe, -math.inf))
        if not curves:
            continue
        stack = np.array(curves)
        seen = np.isfinite(stack).any(axis=0)  # grid points some run has reached
        mean = np.full(grid.shape, np.nan)
        mean[seen] = np.nanmean(stack[:, seen], axis=0)
        ax_a.plot(grid, mean, color=series_colour(i), label=_label(m))
        x = np.arange(len(pipes)) + (i - (len(frenet) - 1) / 2) * width
        ax_b.bar(x, [best_per_pipe.get(p, np.nan) for p in pipes], width, color=series_colour(i),
                 label=_label(m))
    ax_a.set(title="(a) mean training return", xlabel="environment steps", ylabel="return")
    ax_a.grid(True, alpha=0.3)
    ax_a.legend(fontsize="small")
    ax_b.set(title="(b) best deterministic return per task", ylabel="return")
    ax_b.legend(fontsize="small")
    ax_b.set_xticks(np.arange(len(pipes)), list(pipes))
    ax_b.grid(True, axis="y", alpha=0.3)
    return png_bytes(fig)


def _table_html(table: Table) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in table.header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>"
                   for row in table.rows)
    note = f'<p class="note">{html.escape(table.note)}</p>' if table.note else ""
    return (f"<h2>{html.escape(table.title)}</h2><table><tr>{head}</tr>{body}</table>{note}")


def report_html(title: str, preamble: Sequence[str], tables: Sequence[Table],
                images: Sequence[tuple[str, bytes]]) -> str:
    """One self-contained page: the preamble lines, the tables, the PNGs (inlined)."""
    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
             f"</title><style>{CSS}</style></head><body><h1>{html.escape(title)}</h1>"]
    parts += [f"<p>{html.escape(line)}</p>" for line in preamble]
    parts += [_table_html(t) for t in tables]
    for name, data in images:
        encoded = base64.b64encode(data).decode("ascii")
        parts.append(f"<h2>{html.escape(name)}</h2>"
                     f"<img alt='{html.escape(name)}' src='data:image/png;base64,{encoded}'>")
    parts.append("</body></html>\n")
    return "\n".join(parts)
