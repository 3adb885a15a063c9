"""``fpro route``: route pipes with a trained policy, close them on their ports, write outputs."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from fpro.errors import InputError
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
    """Shared body of ``fpro route`` and ``fpro demo`` (:func:`fpro.route_all.route_all`):
    progress on stderr, the summary on stdout, exit code 1 when a pipe is not delivered."""
    from fpro.route_all import route_all

    if all_pipes == bool(pipes):
        raise InputError("give either --pipe NAME (repeatable) or --all", field="--pipe",
                         value=pipes)
    run = route_all(scene_name, None if all_pipes else pipes, policy, out, title,
                    samples=samples, seed=seed, method=method, force=force, layout=layout,
                    log=lambda line: typer.echo(line, err=True))  # fmt: skip
    typer.echo(run.summary())
    missing = run.not_delivered
    if missing:
        typer.echo(f"not delivered (not closed on the port or not collision-free): "
                   f"{', '.join(missing)}", err=True)  # fmt: skip
        raise typer.Exit(code=1)
