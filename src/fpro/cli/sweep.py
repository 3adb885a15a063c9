"""``fpro sweep``: an Optuna study over training settings; best config for fpro train."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer


def sweep(
    config: Annotated[Path, typer.Option("--config", help="Sweep file (YAML): scene, pipe, "
                                         "trials, metric, base, space; docs/scale-out.md.")],
    out: Annotated[
        Path | None, typer.Option(help="Study folder (default: the file's out, else "
                                       "out/sweep/STUDY).")
    ] = None,
    trials: Annotated[
        int | None, typer.Option(help="Trials in the study (completed or pruned), overriding "
                                      "the file's.")
    ] = None,
    workers: Annotated[
        int, typer.Option(help="Trials at once; > 1 runs them as Ray tasks (the dist extra).")
    ] = 1,
    cpus_per_trial: Annotated[
        int, typer.Option(help="CPUs (and torch/numba/BLAS threads) of each Ray task.")
    ] = 1,
    ray_address: Annotated[
        str | None, typer.Option(help="Ray cluster to run on; default: a local Ray.")
    ] = None,
) -> None:
    """Run (or resume) the study; write OUT/best.yaml (a fpro train --config file),
    trials.csv, study.html, study.png and curves.png. Exit code: 0 done, 1 a Ray task failed or no
    trial completed, 2 a user error, 130 interrupted (run it again to resume)."""
    from fpro.errors import InputError
    from fpro.sweep.config import load_sweep
    from fpro.sweep.study import (
        counted,
        locate,
        open_study,
        optimise,
        require_optuna,
        run_on_ray,
        write_best,
        write_plots,
        write_trials,
    )

    require_optuna()
    spec = load_sweep(config)
    if trials is not None:
        if trials < 1:
            raise InputError("must be at least 1", field="--trials", value=trials)
        spec = spec.model_copy(update={"trials": trials})
    if workers < 1:
        raise InputError("must be at least 1", field="--workers", value=workers)
    where = locate(spec, config, out)
    problems: list[str] = []
    from fpro.agents.interrupt import TrainingInterrupted

    try:
        if workers > 1 or ray_address is not None:
            problems = run_on_ray(spec, where, workers, cpus_per_trial, ray_address)
        else:
            optimise(spec, where)
    except (KeyboardInterrupt, TrainingInterrupted):
        typer.echo(f"interrupted; run the same command to resume the study in {where.out}",
                   err=True)
        raise typer.Exit(code=130) from None
    study = open_study(spec, where)
    files = [write_trials(study, where)]
    try:
        best = study.best_trial
    except ValueError:
        best = None
    if best is not None:
        files += [write_best(spec, study, where), *write_plots(study, where)]
    typer.echo(f"study {where.name}: {counted(study)} of {spec.trials} trials completed or "
               f"pruned ({len(study.trials)} in all) in {where.storage}")
    if best is not None:
        typer.echo(f"best: trial {best.number}, {spec.metric} = {best.value:.6g}, "
                   + ", ".join(f"{k} = {v}" for k, v in best.params.items()))
    typer.echo("wrote " + ", ".join(str(f) for f in files))
    for line in problems:
        typer.echo(f"a Ray task failed: {line}", err=True)
    if problems or best is None:
        if best is None:
            typer.echo("no trial completed", err=True)
        raise typer.Exit(code=1)
