"""``write_report``: the HTML page and the PNG figures of one routing run, written atomically."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from fpro.errors import InputError
from fpro.io import atomic_write_bytes, atomic_write_text
from fpro.manufacturing.params import BendLimits
from fpro.manufacturing.plot import render_program_png
from fpro.report.figures import curvature_torsion_png, layout_png, learning_curves_png
from fpro.report.html import render_html
from fpro.report.model import PairGap, PipeReport, check_pipes, file_stem, read_progress
from fpro.report.palette import pipe_colours
from fpro.scene import Scene

REPORT_FILE = "report.html"
LAYOUT_FILE = "layout.png"
PROFILES_FILE = "curvature_torsion.png"
LEARNING_FILE = "learning_curves.png"


def die_axes_file(name: str) -> str:
    """File name of a pipe's die-axis figure: ``die_axes_<pipe>.png``."""
    return f"die_axes_{file_stem(name)}.png"


def write_report(out_dir: str | Path, pipes: list[PipeReport], scene: Scene | None = None,
                 title: str = "fpro report", *, limits: BendLimits | None = None,
                 downloads: Sequence[str] = (), gaps: Sequence[PairGap] = ()) -> Path:
    """Write ``out_dir/report.html`` and the PNG figures beside it; return the HTML path.

    PNGs: ``layout.png``, ``curvature_torsion.png``, ``die_axes_<pipe>.png`` per pipe with a
    program, ``learning_curves.png`` when some pipe has a training log. The κ, τ limits drawn
    (Eq. 19) are ``limits``, else the scene's, else the first program's, else the defaults.
    ``downloads``: files beside the report (relative paths) it links to; ``gaps``: a
    layout's pairwise gaps, tabled under the 3D view.
    A pipe that is a task of ``scene`` has its task's colour (:mod:`fpro.report.palette`).
    Everything is checked and rendered in memory first: a bad input (no pipes, a missing or
    malformed log, ...) raises :class:`~fpro.errors.InputError` and writes nothing.
    """
    pipes = check_pipes(pipes)
    if not isinstance(title, str):
        raise InputError("must be a string", field="title", value=title)
    if scene is not None and not isinstance(scene, Scene):
        raise InputError("must be a Scene or None", field="scene", value=type(scene).__name__)
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError("exists and is not a folder", field="out_dir", value=str(out_dir))
    limits = _limits(limits, scene, pipes)
    progress = {p.name: read_progress(p.progress_csv) for p in pipes if p.progress_csv}
    colours = pipe_colours([p.name for p in pipes], list(scene.tasks) if scene else ())
    files: dict[str, bytes] = {
        LAYOUT_FILE: layout_png(pipes, colours, scene),
        PROFILES_FILE: curvature_torsion_png(pipes, limits, colours),
    }
    for pipe in pipes:
        if pipe.program is not None:
            files[die_axes_file(pipe.name)] = render_program_png(pipe.program)
    if progress:
        files[LEARNING_FILE] = learning_curves_png(pipes, progress, colours)
    page = render_html(pipes, scene, limits, progress, title, colours, list(files),
                       downloads, gaps)
    for name, data in files.items():
        atomic_write_bytes(out_dir / name, data)
    report = out_dir / REPORT_FILE
    atomic_write_text(report, page)
    return report


def _limits(limits: Any, scene: Scene | None, pipes: list[PipeReport]) -> BendLimits:
    if limits is not None:
        if not isinstance(limits, BendLimits):
            raise InputError("must be a BendLimits or None", field="limits", value=limits)
        return limits
    if scene is not None:
        return scene.manufacturing.limits
    for pipe in pipes:
        if pipe.program is not None:
            return pipe.program.limits
    return BendLimits()
