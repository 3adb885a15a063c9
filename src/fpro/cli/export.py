"""``fpro export``: a path's centre line as STEP/IGES, XYZ, CSV, bend table (LRA) or STL."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from fpro.errors import InputError

_HELP_FORMATS = "step (.step/.stp), iges (.iges/.igs), xyz, csv, lra, stl"


def _path_files(items: list[Path]) -> list[Path]:
    """The path files named, a folder standing for its ``*/path.json`` (a route output)."""
    files: list[Path] = []
    for item in items:
        if item.is_dir():
            found = sorted(item.glob("*/path.json"))
            if not found:
                raise InputError("holds no */path.json (a folder written by fpro route)",
                                 field="PATH", value=str(item))  # fmt: skip
            files += found
        else:
            files.append(item)
    return files


def export(
    paths: Annotated[list[Path], typer.Argument(
        metavar="PATH.json...", help="Path files, or a folder of */path.json (fpro route).")],
    fmt: Annotated[str, typer.Option("--format", "-f", help=f"One of {_HELP_FORMATS}.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="File to write; its suffix must "
                                      "match the format.")],
    spacing: Annotated[float, typer.Option(
        help="xyz/csv/stl: largest distance between centre-line samples, mm.")] = 1.0,
    tolerance: Annotated[float, typer.Option(
        help="step/iges: largest distance of the B-spline from the centre line; lra: of "
        "an exact arc from its section, mm.")] = 0.01,
    unit: Annotated[str, typer.Option(help="step: declared length unit: mm, m or inch (iges: mm).")]
    = "mm",
    sections: Annotated[int, typer.Option(help="stl: vertices around the tube.")] = 24,
) -> None:
    """Write PATH.json as a CAD or shop file (docs/export.md). step and iges take several
    pipes (one named centre line each: a whole layout); the others one. Checks everything
    first and writes the file atomically: a refused export leaves no file."""
    from fpro.cad.export import ExportOptions, check_target
    from fpro.cad.export import export as write_export
    from fpro.geometry.path import PipePath

    check_target(fmt, out)
    loaded = [PipePath.load(file) for file in _path_files(paths)]
    opts = ExportOptions(spacing=spacing, tolerance=tolerance, unit=unit,
                         sections=sections)  # fmt: skip
    try:
        result = write_export(loaded, fmt, out, opts)
    except InputError as exc:
        if exc.field in ("spacing", "sections"):
            raise InputError(exc.reason, field=f"--{exc.field}", value=exc.value) from None
        raise
    for note in result.notes:
        typer.echo(note)
    typer.echo(f"wrote {result.file}")
