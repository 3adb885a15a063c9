"""``fpro scene``: check, view and export engine layout scenes."""

from __future__ import annotations

import time
import warnings
from collections import Counter
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from fpro.scene import load_field, load_scene
from fpro.scene.loader import Scene, builtin_names
from fpro.scene.ports import port_problem

app = typer.Typer(
    help="Engine layout scenes: check a scene file, view it, export it.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

SceneArg = Annotated[
    str,
    typer.Argument(help=f"A built-in name ({', '.join(builtin_names())}) or a .yaml/.json file."),
]


@contextmanager
def _warnings_as_lines() -> Iterator[None]:
    """Show library warnings as one ``warning:`` line each on stderr."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield
    for w in caught:
        typer.echo(f"warning: {w.message}", err=True)


def _load(scene: str) -> Scene:
    return load_scene(Path(scene) if Path(scene).suffix else scene)


@app.command("check")
def check(
    scene: SceneArg,
    cache_dir: Annotated[
        Path | None, typer.Option(help="Field cache folder (default ~/.cache/fpro).")
    ] = None,
    strict: Annotated[
        bool, typer.Option(help="Exit 1 when a task is trivial or a port is not in free space.")
    ] = False,
) -> None:
    """Validate a scene, build or load its collision field and summarise its tasks."""
    with _warnings_as_lines():
        sc = _load(scene)
        t0 = time.perf_counter()
        field = load_field(sc, cache_dir=cache_dir)
        seconds = time.perf_counter() - t0
    kinds = Counter(ob.type for ob in sc.obstacles)
    lo, hi = sc.bounds
    typer.echo(f"scene {sc.name} ({sc.source})")
    typer.echo(
        f"  {len(sc.obstacles)} obstacles ("
        + ", ".join(f"{n} {k}" for k, n in sorted(kinds.items()))
        + f"), {len(sc.ports)} ports, {len(sc.tasks)} pipe tasks"
    )
    typer.echo(f"  bounds {lo.tolist()} .. {hi.tolist()} mm")
    nx, ny, nz = field.shape
    how = "loaded from cache" if field.from_cache else "built"
    typer.echo(
        f"  field {nx} x {ny} x {nz} nodes at {field.spacing.max():.3g} mm, "
        f"{field.memory_mb:.1f} MB, {how} in {seconds:.2f} s"
    )
    problems = 0
    if sc.tasks:
        typer.echo(
            f"  {'task':<10} {'start -> target':<40} {'ports mm':>8}  {'straight line':<13}  "
            "ports free"
        )
    for task in sc.tasks.values():
        a, b = task.start.position, task.target.position
        line = a + np.linspace(0.0, 1.0, 1000)[:, None] * (b - a)
        blocked = bool(field.collides(line, task.radius).any())
        free = [port_problem(field, p, task.radius) is None for p in (task.start, task.target)]
        problems += (not blocked) + (not all(free))
        typer.echo(
            f"  {task.name:<10} {task.start.name + ' -> ' + task.target.name:<40} "
            f"{task.port_distance:>8.1f}  {'collides' if blocked else 'FREE (trivial)':<13}  "
            + " ".join("yes" if f else "NO" for f in free)
        )
    if strict and problems:
        typer.echo(f"{problems} task problem(s)", err=True)
        raise typer.Exit(1)


@app.command("show")
def show(
    scene: SceneArg,
    out: Annotated[Path, typer.Option("--out", help="The HTML file to write.")],
) -> None:
    """Write an interactive 3D view (one self-contained HTML file)."""
    from fpro.errors import InputError
    from fpro.report.scene_view import write_scene_html

    if out.suffix.lower() not in (".html", ".htm"):
        raise InputError("the view is an .html file", field="--out", value=str(out))
    with _warnings_as_lines():
        sc = _load(scene)
    write_scene_html(sc, out)
    typer.echo(f"wrote {out}")


@app.command("export")
def export(
    scene: SceneArg,
    out: Annotated[
        Path | None, typer.Option("--out", help="The obstacles, each its own body: .stl (one "
                                  "named solid each), .obj (one named object each), or a folder "
                                  "(one .stl each and a scene.yaml that loads them back).")
    ] = None,
    ports: Annotated[
        Path | None, typer.Option("--ports", help="Ports and tasks as a .json file.")
    ] = None,
) -> None:
    """Export the obstacles (each its own body) and/or the ports and tasks as JSON."""
    from fpro.errors import InputError
    from fpro.scene.export import export_scene

    if out is None and ports is None:
        raise InputError("give --out FILE.stl|.obj|.ply and/or --ports FILE.json", field="export")
    with _warnings_as_lines():
        sc = _load(scene)
    export_scene(sc, out, ports)
    for path in (out, ports):
        if path is not None:
            typer.echo(f"wrote {path}")
