"""``fpro bench``: the paper's comparisons (Tables 2-3, Fig. 6-9) on any scene, resumable,
spread over Ray workers; ``fpro bench collect`` merges stores (docs/scale-out.md)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from fpro.errors import InputError

app = typer.Typer(help="The paper's comparison: method x pipe x seed into a store folder.")


def _names(value: str | None, option: str) -> tuple[str, ...] | None:
    if value is None:
        return None
    names = tuple(n.strip() for n in value.split(",") if n.strip())
    if not names:
        raise InputError("give comma-separated names", field=option, value=value)
    return names


@app.callback(invoke_without_command=True)
def bench(
    ctx: typer.Context,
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
    seed: Annotated[
        list[int] | None,
        typer.Option("--seed", help="Run exactly this seed (repeatable; instead of --seeds)."),
    ] = None,
    steps: Annotated[
        int | None, typer.Option(help="Environment steps per run, every method (default "
                                      "500,000).")
    ] = None,
    paper_budget: Annotated[
        bool, typer.Option(help="The paper's 4,000,000 steps per run (about 10 CPU-hours "
                                "per seed of the full comparison).")
    ] = False,
    out: Annotated[Path, typer.Option(help="Store folder (finished or claimed runs are "
                                           "skipped).")] = Path("out/bench"),
    workers: Annotated[
        int, typer.Option(help="Runs at once; > 1 runs them as Ray tasks (the dist extra).")
    ] = 1,
    cpus_per_job: Annotated[
        int, typer.Option(help="CPUs (and torch/numba/BLAS threads) of each Ray task.")
    ] = 1,
    ray_address: Annotated[
        str | None, typer.Option(help="Ray cluster to run on ('auto': the one this machine "
                                      "joined); default: a local Ray.")
    ] = None,
    progress: Annotated[bool, typer.Option(help="Show the progress display.")] = True,
) -> None:
    """Run method x pipe x seed; write OUT/results.csv, tables.md, figures, report.html
    from every run in the store.

    Exit code: 0 every requested run done, 1 some method could not run here (named; its
    extra is not installed) or a run failed on a Ray worker, 2 a user error. Runs another
    live process has claimed are left to it (named).
    """
    if ctx.invoked_subcommand is not None:
        return
    from fpro.bench.runner import ALL_METHODS, DEFAULT_STEPS, PAPER_STEPS, BenchSpec, run_bench

    if paper_budget and steps is not None:
        raise InputError("give --steps or --paper-budget, not both", field="--steps",
                         value=steps)
    if seed and ctx.get_parameter_source("seeds").name != "DEFAULT":
        raise InputError("give --seeds N or --seed K, not both", field="--seed", value=seed)
    if workers > 1 or ray_address is not None:
        from fpro.distributed import require_ray

        require_ray("--workers" if ray_address is None else "--ray-address",
                    workers if ray_address is None else ray_address)
    budget = PAPER_STEPS if paper_budget else (steps if steps is not None else DEFAULT_STEPS)
    spec = BenchSpec(
        scene=scene, out=out, methods=_names(methods, "--methods") or ALL_METHODS,
        pipes=_names(pipes, "--pipes"), seeds=seeds, steps=budget,
        seed_list=tuple(seed) if seed else None, workers=workers, cpus_per_job=cpus_per_job,
        ray_address=ray_address,
    )  # fmt: skip
    outcome = run_bench(spec, progress=progress, notify=typer.echo if not progress else None)
    typer.echo(f"{len(outcome.ran)} runs done, {len(outcome.skipped)} skipped (finished before)"
               + (f", {len(outcome.claimed)} held by another process" if outcome.claimed
                  else "")
               + (f"; not available: {', '.join(outcome.unavailable)}"
                  if outcome.unavailable else ""))
    typer.echo("wrote " + ", ".join(str(f) for f in outcome.files[:2])
               + f" and {len(outcome.files) - 2} more in {out}")
    problems = [f"not run: {', '.join(outcome.unavailable)}"] if outcome.unavailable else []
    problems += [f"failed: {m} {p} seed {k}: {why}" for (m, p, k), why in outcome.failed]
    if outcome.claimed:
        typer.echo(f"{len(outcome.claimed)} runs held by another process: not in the tables "
                   "until it finishes (run again, or fpro bench collect, then)", err=True)
    for line in problems:
        typer.echo(line, err=True)
    if problems:
        raise typer.Exit(code=1)


@app.command("collect")
def collect(
    stores: Annotated[list[Path], typer.Argument(help="Store folders to merge (bench --out).")],
    out: Annotated[Path, typer.Option(help="The merged store (may be one of the DIRs).")],
    scene: Annotated[
        str | None, typer.Option(help="Scene file, where the stored scene name is not one.")
    ] = None,
) -> None:
    """Merge stores from several machines into OUT; rebuild results.csv, tables.md, report."""
    from fpro.bench.collect import collect as merge

    outcome = merge(stores, out, scene)
    typer.echo(f"{len(outcome.copied)} runs copied, {len(outcome.present)} present already"
               + (f", {len(outcome.busy)} claimed in {out} (left)" if outcome.busy else ""))
    typer.echo("wrote " + ", ".join(str(f) for f in outcome.files[:2])
               + f" and {len(outcome.files) - 2} more in {out}")
