"""``fpro route``: route pipes with a trained policy, close them on their ports, write outputs."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from fpro.errors import FproError, InputError
from fpro.route import DEFAULT_SAMPLES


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
) -> None:
    """Route, close exactly on the target port, and write DIR/<pipe>/ files and DIR/report.html.

    Exit code: 0 every pipe delivered (closed on its port, collision-free), 1 some pipe
    not delivered (its files are still written, with closed = false), 2 a user error.
    """
    run_routes(scene, pipe or [], all_pipes, policy, out, samples=samples, seed=seed,
               method=method, force=force)


def run_routes(scene_name: str, pipes: list[str], all_pipes: bool, policy: Path | None,
               out: Path, title: str = "fpro route", *, samples: int = DEFAULT_SAMPLES,
               seed: int = 0, method: str = "auto", force: bool = False) -> None:
    """Shared body of ``fpro route`` and ``fpro demo``."""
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
    routed = []
    for name in names:
        typer.echo(f"routing {name} ...", err=True)
        routed.append(route_pipe(scene, name, files[name], field, method=method,
                                 samples=samples, seed=seed, force_policy=force))  # fmt: skip
    for item in routed:
        write_pipe(out, item)
    reports = [
        PipeReport(r.name, r.path, r.program, r.metrics(),
                   None if files[r.name] is None else _progress_log(files[r.name]))
        for r in routed
    ]
    html = write_report(out, reports, scene, title=f"{title}: {scene.name}")
    typer.echo(metrics_table(routed))
    closed = sum(r.closure.closed for r in routed)
    typer.echo(f"\n{closed}/{len(routed)} pipes closed on their ports. Wrote {out}/<pipe>/"
               f"{{path.json, program.csv, program.json, program.png, pipe.stl, metrics.json}} "
               f"and {html}")
    missing = [r.name for r in routed
               if not (r.closure.closed and r.metrics()["collision_free"])]  # fmt: skip
    if missing:
        typer.echo(f"not delivered (not closed on the port or not collision-free): "
                   f"{', '.join(missing)}", err=True)  # fmt: skip
        raise typer.Exit(code=1)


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
