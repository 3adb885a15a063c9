"""``fpro path``: build a path file's samples, tube mesh and centre-line CSV from its nodes."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from fpro.errors import InputError
from fpro.io import atomic_write_bytes, atomic_write_text

app = typer.Typer(
    help="Pipe paths (nodes s, kappa, tau + start pose; see docs/path-format.md).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


@app.callback()
def _group() -> None:
    """Pipe paths (nodes s, kappa, tau + start pose; see docs/path-format.md)."""


@app.command("build")
def build(
    path_file: Annotated[Path, typer.Argument(metavar="IN.json", help="Path file with nodes.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="Path file to write, with samples.")],
    spacing: Annotated[float, typer.Option(help="Largest sample spacing, mm.")] = 1.0,
    method: Annotated[str, typer.Option(help="Integrator: magnus or rk4.")] = "magnus",
    mesh: Annotated[
        Path | None, typer.Option(help="Also write the tube mesh (.stl, .ply, .obj).")
    ] = None,
    csv: Annotated[Path | None, typer.Option(help="Also write the centre line as CSV.")] = None,
    sections: Annotated[int, typer.Option(help="Vertices around the tube mesh.")] = 24,
) -> None:
    """Read IN.json, integrate its nodes (Eq. 12) and write OUT.json with samples."""
    from fpro.geometry.path import PipePath, dumps, mesh_format

    try:
        mesh_type = mesh_format(mesh) if mesh is not None else ""
    except InputError as exc:
        raise InputError(exc.reason, field="--mesh", value=exc.value) from None
    path = PipePath.load(path_file)
    try:
        doc = path.to_dict(spacing, method)
        mesh_data = path.mesh_bytes(mesh_type, spacing, sections) if mesh is not None else None
        csv_text = path.csv_text(spacing) if csv is not None else None
    except InputError as exc:  # option values: name the option, not a file field
        raise InputError(exc.reason, field=f"--{exc.field}", value=exc.value) from None
    # everything is computed and valid: now write, each file atomically
    atomic_write_text(out, dumps(doc))
    written = [out]
    if mesh is not None and mesh_data is not None:
        atomic_write_bytes(mesh, mesh_data)
        written.append(mesh)
    if csv is not None and csv_text is not None:
        atomic_write_text(csv, csv_text)
        written.append(csv)
    n = len(doc["samples"]["s"])
    typer.echo(f"{path_file}: {path.length:g} mm, {n} samples at <= {spacing:g} mm")
    for file in written:
        typer.echo(f"wrote {file}")
