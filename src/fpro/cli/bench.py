"""``fpro bench``: the paper's comparisons (Tables 2-3, Fig. 6-9) on any scene, resumable."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from fpro.errors import InputError


def _names(value: str | None, option: str) -> tuple[str, ...] | None:
    if value is None:
        return None
    names = tuple(n.strip() for n in value.split(",") if n.strip())
    if not names:
        raise InputError("give comma-separated names", field=option, value=value)
    return names


def bench(
    scene: Annotated[str, typer.Option(help="Built-in scene name or scene file.")] = "aeroengine",
    methods: Annotated[
        str | None,
        typer.Option(help="Comma-separated methods (default: fpro,fpro-n,fpro-r,sac,td3,ppg,"
                          "slpr,m-slpr,search)."),
    ] = None,
    pipes: Annotated[
        str | None, typer.Option(help="Comma-separated pipe tasks (default: every task).")
    ] = None,
    seeds: Annotated[int, typer.Option(help="Seeds per method and pipe (0..N-1).")] = 3,
    steps: Annotated[
        int | None, typer.Option(help="Environment steps per run, every method (default "
                                      "500,000).")
    ] = None,
    paper_budget: Annotated[
        bool, typer.Option(help="The paper's 4,000,000 steps per run (hours per off-policy run).")
    ] = False,
    out: Annotated[Path, typer.Option(help="Output folder (finished runs are skipped).")] = Path(
        "out/bench"
    ),
    progress: Annotated[bool, typer.Option(help="Show the progress display.")] = True,
) -> None:
    """Run method x pipe x seed; write OUT/results.csv, tables.md, figures, report.html.

    Exit code: 0 every requested run done, 1 some method could not run here (named; its
    extra is not installed), 2 a user error.
    """
    from fpro.bench.runner import ALL_METHODS, DEFAULT_STEPS, PAPER_STEPS, BenchSpec, run_bench

    if paper_budget and steps is not None:
        raise InputError("give --steps or --paper-budget, not both", field="--steps",
                         value=steps)
    budget = PAPER_STEPS if paper_budget else (steps if steps is not None else DEFAULT_STEPS)
    spec = BenchSpec(
        scene=scene, out=out, methods=_names(methods, "--methods") or ALL_METHODS,
        pipes=_names(pipes, "--pipes"), seeds=seeds, steps=budget,
    )  # fmt: skip
    outcome = run_bench(spec, progress=progress, notify=typer.echo if not progress else None)
    typer.echo(f"{len(outcome.ran)} runs done, {len(outcome.skipped)} skipped (finished before)"
               + (f"; not available: {', '.join(outcome.unavailable)}"
                  if outcome.unavailable else ""))
    typer.echo("wrote " + ", ".join(str(f) for f in outcome.files[:2])
               + f" and {len(outcome.files) - 2} more in {out}")
    if outcome.unavailable:
        typer.echo(f"not run: {', '.join(outcome.unavailable)}", err=True)
        raise typer.Exit(code=1)
