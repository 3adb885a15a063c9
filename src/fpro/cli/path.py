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
    if csv is not None and csv.suffix.lower() != ".csv":
        raise InputError("must end in .csv (for STEP, IGES or XYZ use `fpro export`)",
                         field="--csv", value=str(csv))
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


@app.command("fit")
def fit(
    points: Annotated[Path, typer.Argument(
        metavar="POINTS", help="Centre line: CSV, XYZ, STEP or IGES.")],
    scene: Annotated[str, typer.Option(help="Built-in scene name or scene file.")],
    pipe: Annotated[str, typer.Option(help="Pipe task: its ports, diameter and limits.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="Path file to write (.json).")],
    node_spacing: Annotated[float, typer.Option(help="Distance between nodes, mm.")] = 20.0,
    close: Annotated[bool, typer.Option(
        help="Also close the fitted pipe exactly on the target port (docs/refinement.md)."
    )] = True,
) -> None:
    """Fit kappa/tau nodes to a centre line (a search path, a CAD centre line, a scan
    axis): the pipe starts on the start port along its direction and stays within the
    bending limits (Eq. 19); prints the distance to the input."""
    import numpy as np

    from fpro.cad.centreline import read_centre_line
    from fpro.geometry.fit import fit_centreline
    from fpro.geometry.path import dumps
    from fpro.scene import load_field, load_scene

    if node_spacing <= 0:
        raise InputError("must be > 0", field="--node-spacing", value=node_spacing)
    xyz = read_centre_line(points)
    loaded = load_scene(scene)
    if pipe not in loaded.tasks:
        raise InputError(f"is not a task of the scene (tasks: {', '.join(loaded.tasks)})",
                         field="--pipe", value=pipe)  # fmt: skip
    task = loaded.tasks[pipe]
    start = np.asarray(task.start.position, float)
    offset = float(np.linalg.norm(xyz[0] - start))
    if offset > task.radius:
        raise InputError(f"the first point is {offset:.1f} mm from the start port of {pipe} "
                         f"(at {start.tolist()})", file=points)  # fmt: skip
    xyz[0] = start
    limits = loaded.manufacturing.limits
    result = fit_centreline(
        xyz, r_min_mm=limits.R_min_mm, kappa_range=limits.signed_kappa_range,
        tau_range=limits.tau_range, torsion_ratio=limits.torsion_ratio_max,
        diameter=task.diameter,
        start_direction=task.start.direction, end_direction=-np.asarray(task.target.direction),
        node_spacing_mm=node_spacing, name=pipe,
    )  # fmt: skip
    path, note = result.path, ""
    if close:
        from fpro.refine import close_task

        closure = close_task(path, task, load_field(loaded), limits,
                             machine=loaded.manufacturing.machine)  # fmt: skip
        path = closure.path
        note = f"; closure: {closure.message}, PL {path.length:.1f} mm"
    atomic_write_text(out, dumps(path.to_dict()))
    typer.echo(f"{points}: {len(xyz)} points, {result.path.length:.1f} mm fitted with "
               f"{len(result.path.nodes_s)} nodes: max distance {result.max_error_mm:.2f} mm, "
               f"rms {result.rms_error_mm:.2f} mm{note}")  # fmt: skip
    typer.echo(f"wrote {out}")
