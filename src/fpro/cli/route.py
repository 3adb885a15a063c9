"""``fpro route``: route pipes with a trained policy, close them on their ports, write outputs."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from fpro.errors import FproError, InputError
from fpro.route import DEFAULT_SAMPLES

if TYPE_CHECKING:
    from fpro.layout import LayoutResult


def route(
    scene: Annotated[str, typer.Option("--scene", help="Built-in scene name or scene file.")
                     ] = "aeroengine",
    pipe: Annotated[list[str] | None, typer.Option(
        "--pipe", help="Pipe task to route (repeatable).")] = None,
    all_pipes: Annotated[bool, typer.Option("--all", help="Route every task of the scene.")
                         ] = False,
    policy: Annotated[Path | None, typer.Option(
        "--policy",
        help="policy.pt, or a folder of <pipe>.pt / <pipe>/policy.pt; default: the shipped ones.",
    )] = None,
    out: Annotated[Path, typer.Option("--out", help="Output folder.")] = Path("out/route"),
    samples: Annotated[int, typer.Option(
        "--samples", min=0,
        help="Stochastic rollouts drawn beside the deterministic one as closure candidates.",
    )] = DEFAULT_SAMPLES,
    seed: Annotated[int, typer.Option("--seed", min=0, help="Seed of those rollouts.")] = 0,
    method: Annotated[str, typer.Option(
        "--method",
        help="auto (default): the policy's route (where one exists) and the fitted search "
        "route, shortest closed pipe wins; policy; search (no training needed).",
    )] = "auto",
    force: Annotated[bool, typer.Option(
        "--force", help="Use a policy trained for another task (with a warning).")] = False,
    independent: Annotated[bool, typer.Option(
        "--independent", help="Route each pipe on its own, blind to the others (several "
        "pipes are otherwise routed as one layout, clear of each other: docs/layout.md).",
    )] = False,
) -> None:
    """Route, close exactly on the target port, and write DIR/<pipe>/ files and DIR/report.html.

    Several pipes (--all, or --pipe more than once) are routed as one layout, each clear
    of the others by pipe_clearance, with DIR/layout.json and DIR/layout.stl.

    Exit code: 0 every pipe delivered (closed on its port, collision-free), 1 some pipe
    not delivered (its files are still written, with closed = false), 2 a user error.
    """
    run_routes(scene, pipe or [], all_pipes, policy, out, samples=samples, seed=seed,
               method=method, force=force, layout=not independent)


def run_routes(scene_name: str, pipes: list[str], all_pipes: bool, policy: Path | None,
               out: Path, title: str = "fpro route", *, samples: int = DEFAULT_SAMPLES,
               seed: int = 0, method: str = "auto", force: bool = False,
               layout: bool = False) -> None:  # fmt: skip
    """Shared body of ``fpro route`` and ``fpro demo``; with ``layout``, several pipes are
    routed together (``fpro.layout``)."""
    from fpro.report import PipeReport, write_report
    from fpro.route import (
        METHODS,
        find_policy,
        metrics_table,
        policy_mismatch,
        route_pipe,
        write_pipe,
    )
    from fpro.scene import load_field, load_scene

    if all_pipes == bool(pipes):
        raise InputError("give either --pipe NAME (repeatable) or --all", field="--pipe",
                         value=pipes)
    if method not in METHODS:
        raise InputError(f"choose one of {', '.join(METHODS)}", field="--method", value=method)
    scene = load_scene(scene_name)
    names = list(scene.tasks) if all_pipes else pipes
    for name in names:
        if name not in scene.tasks:
            raise InputError(f"is not a task of scene {scene.name!r} "
                             f"(tasks: {', '.join(scene.tasks)})", field="--pipe", value=name)
    files = {name: None if method == "search" else
             find_policy(policy, scene.name, name, required=method == "policy")
             for name in names}  # fmt: skip
    for name, file in files.items():  # before anything is routed or written
        mismatch = None if file is None else policy_mismatch(_identity(file), scene, name, file)
        if mismatch is not None and not force:
            raise FproError(mismatch)
        if mismatch is not None:
            typer.echo(f"warning: {mismatch.split(': train one')[0]} (--force)", err=True)
    field = load_field(scene)
    options = {"samples": samples, "seed": seed, "force_policy": force}
    routed, unrouted, result = [], [], None
    if layout and len(names) > 1:
        from fpro.layout import route_layout

        result = route_layout(scene, names, field, policy_files=files, method=method,
                              log=lambda line: typer.echo(line, err=True), **options)
        routed = [r for n in names if (r := result.routed.get(n)) is not None]
        unrouted = [n for n in names if result.routed.get(n) is None]
    for name in [] if result is not None else names:
        typer.echo(f"routing {name} ...", err=True)
        routed.append(route_pipe(scene, name, files[name], field, method=method, **options))
    for item in routed:
        write_pipe(out, item)
    gap_text = "" if result is None else _write_layout(out, result)
    reports = [
        PipeReport(r.name, r.path, r.program, r.metrics(),
                   None if files[r.name] is None else _progress_log(files[r.name]))
        for r in routed
    ]
    html = write_report(out, reports, scene, title=f"{title}: {scene.name}")
    typer.echo(metrics_table(routed))
    if gap_text:
        typer.echo(gap_text)
    closed = sum(r.closure.closed for r in routed)
    typer.echo(f"\n{closed}/{len(routed)} pipes closed on their ports. Wrote {out}/<pipe>/"
               f"{{path.json, program.csv, program.json, program.png, pipe.stl, metrics.json}} "
               f"and {html}")
    missing = unrouted + [r.name for r in routed
                          if not (r.closure.closed and r.metrics()["collision_free"])]  # fmt: skip
    if missing:
        typer.echo(f"not delivered (not closed on the port or not collision-free): "
                   f"{', '.join(missing)}", err=True)  # fmt: skip
        raise typer.Exit(code=1)


def _write_layout(out: Path, result: LayoutResult) -> str:
    """Write ``layout.json`` and ``layout.stl``; the pairwise gap table to print."""
    from fpro.layout import gap_report, gap_table, write_layout

    gaps, required = gap_report(result)
    files = write_layout(out, result, gaps, required)
    lines = [f"\npairwise surface gaps (mm, exact tube geometry), layout order "
             f"{', '.join(result.order)}, re-routed: {', '.join(result.rerouted) or 'none'}",
             gap_table(gaps, required)]  # fmt: skip
    for name, failure in result.failures.items():
        blocked = ", ".join(failure["blocked_by"]) or "the scene's obstacles"
        lines.append(f"{name}: {failure['message']}; blocked by {blocked}")
    lines.append(f"Wrote {files['json']} and {files['stl']}")
    return "\n".join(lines)


def _identity(policy_file: Path) -> dict:
    """What a policy file says it was trained for (``Policy.identity``)."""
    from fpro.agents import load_policy

    return load_policy(policy_file).identity


def _progress_log(policy_file: Path) -> Path | None:
    """The training log beside a policy (``progress.csv`` or ``<pipe>.progress.csv``)."""
    for candidate in (policy_file.parent / "progress.csv",
                      policy_file.with_suffix(".progress.csv")):
        if candidate.is_file():
            return candidate
    return None
