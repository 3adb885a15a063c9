"""An Optuna study over training settings: TPE sampling, median pruning on the training
curve, the study in an Optuna storage (SQLite by default: resumable), trials in this
process or as Ray tasks (docs/scale-out.md).

A trial trains FPRO-PPO with the sweep's ``base`` settings plus its sampled values (through
``fpro.agents.run_config``, as ``fpro train --config --set`` would) in
``OUT/trials/<number>``; at every evaluation it reports the sweep's metric (step = the
evaluation's number) and is pruned when the median rule says so. Its value is the best
reported value. The study stops when ``trials`` trials have completed or been pruned,
counted over every run of the command, so running it again resumes it; a trial whose
process was killed is marked failed once its heartbeat is stale and is tried again.
"""

from __future__ import annotations

import math
import shutil
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from fpro.agents.run_config import load_run_config
from fpro.errors import FproError, InputError
from fpro.io import atomic_write_bytes, atomic_write_text, csv_text
from fpro.sweep.config import SweepConfig, assignment

#: The files a sweep writes in its folder.
BEST_FILE = "best.yaml"
PLOT_HTML = "study.html"
PLOT_PNG = "study.png"
CURVES_PNG = "curves.png"
TRIALS_CSV = "trials.csv"


def require_optuna() -> Any:
    """The ``optuna`` module, or a one-line InputError naming the extra."""
    try:
        import optuna
    except ImportError:
        raise InputError("needs Optuna, which is not installed: pip install 'fpro[sweep]'",
                         field="fpro sweep") from None  # fmt: skip
    return optuna


@dataclass(frozen=True)
class Where:
    """Where a study lives: its name, storage URL and output folder."""

    name: str
    storage: str
    out: Path


def locate(sweep: SweepConfig, file: Path, out: Path | None = None) -> Where:
    """The study's name (default: the sweep file's stem), folder and storage URL."""
    name = sweep.study or Path(file).stem
    folder = Path(out or sweep.out or Path("out") / "sweep" / name).absolute()
    storage = sweep.storage or f"sqlite:///{folder / 'study.db'}"
    return Where(name, storage, folder)


def _storage(storages: Any, url: str, heartbeat_s: int, retry: dict[str, Any]) -> Any:
    """Optuna's RDB storage; tried again when another process created the same fresh
    database's tables at the same moment (SQLite: a unique-constraint error)."""
    from sqlalchemy.exc import IntegrityError, OperationalError

    for attempt in range(3):
        try:
            return storages.RDBStorage(url, heartbeat_interval=heartbeat_s,
                                       grace_period=3 * heartbeat_s, **retry)  # fmt: skip
        except (IntegrityError, OperationalError):
            if attempt == 2:
                raise
            time.sleep(0.5 * (attempt + 1))
    raise AssertionError("unreachable")


def open_study(sweep: SweepConfig, where: Where) -> Any:
    """The study (created, or loaded to resume), with its sampler and pruner."""
    optuna = require_optuna()
    where.out.mkdir(parents=True, exist_ok=True)
    storages = optuna.storages
    with warnings.catch_warnings():  # heartbeats are "experimental" in Optuna's words
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        if hasattr(storages, "RetryHeartbeatStaleTrialCallback"):  # Optuna >= 4.9
            retry = {"heartbeat_stale_trial_callback":
                     storages.RetryHeartbeatStaleTrialCallback(max_retry=1)}
        else:
            retry = {"failed_trial_callback": storages.RetryFailedTrialCallback(max_retry=1)}
        storage = _storage(storages, where.storage, sweep.heartbeat_s, retry)
    pruner = (optuna.pruners.MedianPruner(n_startup_trials=sweep.pruner.startup_trials,
                                          n_warmup_steps=sweep.pruner.warmup_evaluations)
              if sweep.pruner.enabled else optuna.pruners.NopPruner())  # fmt: skip
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna.create_study(
        study_name=where.name, storage=storage, load_if_exists=True,
        sampler=optuna.samplers.TPESampler(seed=sweep.seed), pruner=pruner,
        direction=sweep.direction,
    )  # fmt: skip


def counted(study: Any) -> int:
    """Trials that count towards the budget: completed or pruned."""
    from optuna.trial import TrialState

    return len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.PRUNED)))


def suggest(trial: Any, key: str, dim: Any) -> Any:
    """The trial's value of one dimension (``fpro.sweep.config.Dimension``)."""
    if dim.choices is not None:
        return trial.suggest_categorical(key, dim.choices)
    if dim.is_int:
        return trial.suggest_int(key, dim.low, dim.high, step=dim.step or 1, log=dim.log)
    return trial.suggest_float(key, float(dim.low), float(dim.high), step=dim.step,
                               log=dim.log)  # fmt: skip


def trial_settings(sweep: SweepConfig, params: dict[str, Any]) -> tuple[Any, Any]:
    """(PPOConfig, EnvConfig) of the base settings with ``params`` set."""
    return load_run_config(None, [assignment(k, v) for k, v in params.items()],
                           base=sweep.base)  # fmt: skip


class Objective:
    """Train one trial and return its best reported metric (picklable: Ray ships it)."""

    def __init__(self, sweep: SweepConfig, out: Path) -> None:
        self.sweep, self.out = sweep, Path(out)

    def __call__(self, trial: Any) -> float:
        import optuna

        from fpro.agents import train

        sweep = self.sweep
        params = {key: suggest(trial, key, dim) for key, dim in sweep.space.items()}
        ppo, env = trial_settings(sweep, params)
        folder = self.out / "trials" / f"{trial.number:04d}"
        if folder.exists():  # a study reset over an old folder: the trial number is new
            shutil.rmtree(folder)
        values: list[float] = []

        def report(row: dict[str, float]) -> None:
            value = float(row.get(sweep.metric, math.nan))
            if not math.isfinite(value):
                return
            values.append(value)
            trial.report(value, step=len(values))
            if trial.should_prune():
                raise optuna.TrialPruned(f"{sweep.metric} {value:.4g} at evaluation "
                                         f"{len(values)}: below the median")  # fmt: skip

        train(sweep.scene, sweep.pipe, ppo, folder, progress=False, env_config=env,
              callbacks=[report])  # fmt: skip
        if not values:
            raise FproError(f"trial {trial.number}: {sweep.metric} was never reported")
        return max(values) if sweep.direction == "maximize" else min(values)


def optimise(sweep: SweepConfig, where: Where, cpus: int | None = None) -> int:
    """Run trials until the study has ``sweep.trials`` completed or pruned ones; returns
    the number this call ran. The body of a Ray task too (``cpus``: its thread limit)."""
    from optuna.study import MaxTrialsCallback
    from optuna.trial import TrialState

    if cpus is not None:
        from fpro.distributed import limit_threads

        limit_threads(cpus)
    study = open_study(sweep, where)
    before = len(study.trials)
    if counted(study) < sweep.trials:
        stop = MaxTrialsCallback(sweep.trials, states=(TrialState.COMPLETE, TrialState.PRUNED))
        study.optimize(Objective(sweep, where.out), callbacks=[stop], gc_after_trial=True)
    return len(study.trials) - before


def run_on_ray(sweep: SweepConfig, where: Where, workers: int, cpus: int,
               address: str | None) -> list[str]:
    """``workers`` Ray tasks each running ``optimise`` on the shared study (created here
    first: tasks creating a fresh storage at once collide); their failures, one line each."""
    from fpro.distributed import one_line, ray_session

    open_study(sweep, where)  # the tables and the study exist before the tasks race for them
    with ray_session(address, workers * cpus, cpus, "--workers", workers) as ray:
        task = ray.remote(optimise).options(num_cpus=cpus, max_retries=0)
        refs = [task.remote(sweep, where, cpus) for _ in range(workers)]
        failures = []
        for ref in refs:
            try:
                ray.get(ref)
            except ray.exceptions.RayError as exc:
                failures.append(one_line(exc))
        return failures


def write_best(sweep: SweepConfig, study: Any, where: Where) -> Path:
    """``best.yaml``: the best trial's settings as a ``fpro train --config`` file (the
    fields that differ from the defaults)."""
    best = study.best_trial
    ppo, env = trial_settings(sweep, best.params)
    doc = {"ppo": ppo.model_dump(mode="json", exclude_defaults=True),
           "env": env.model_dump(mode="json", exclude_defaults=True)}  # fmt: skip
    head = (f"# fpro train --config {BEST_FILE}: study {where.name!r}, trial {best.number}, "
            f"{sweep.metric} = {best.value:.6g} ({sweep.direction}) on {sweep.scene}/"
            f"{sweep.pipe}\n")  # fmt: skip
    file = where.out / BEST_FILE
    atomic_write_text(file, head + yaml.safe_dump(doc, sort_keys=False))
    return file


def write_trials(study: Any, where: Where) -> Path:
    """``trials.csv``: number, state, value, evaluations and the sampled values."""
    keys = sorted({k for t in study.trials for k in t.params})
    rows = [{"number": t.number, "state": t.state.name, "value": t.value,
             "evaluations": len(t.intermediate_values), **t.params}
            for t in study.trials]  # fmt: skip
    file = where.out / TRIALS_CSV
    atomic_write_text(file, csv_text(rows, ["number", "state", "value", "evaluations", *keys]))
    return file


def write_plots(study: Any, where: Where) -> list[Path]:
    """``study.html`` (Optuna's history, training curves and parallel coordinates, plotly),
    ``study.png`` (the history) and ``curves.png`` (every trial's reported values)."""
    import plotly.io as pio
    from optuna import visualization as vis
    from optuna.exceptions import ExperimentalWarning

    figures = [vis.plot_optimization_history(study), vis.plot_intermediate_values(study)]
    if len(study.get_trials(deepcopy=False, states=None)) > 1 and study.best_trial.params:
        figures.append(vis.plot_parallel_coordinate(study))
    parts = [pio.to_html(f, include_plotlyjs=i == 0, full_html=False)
             for i, f in enumerate(figures)]  # fmt: skip
    html = (f"<!doctype html><html><head><meta charset='utf-8'><title>fpro sweep "
            f"{where.name}</title></head><body><h1>fpro sweep: {where.name}</h1>"
            + "".join(parts) + "</body></html>")  # fmt: skip
    atomic_write_text(where.out / PLOT_HTML, html)
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = [where.out / PLOT_HTML]
    for name, plot in ((PLOT_PNG, vis.matplotlib.plot_optimization_history),
                       (CURVES_PNG, vis.matplotlib.plot_intermediate_values)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ExperimentalWarning)
            ax = plot(study)
        if ax.get_legend() is not None and len(study.trials) > 10:
            ax.get_legend().remove()  # a legend of every trial would hide the plot
        buffer = io.BytesIO()
        ax.figure.savefig(buffer, format="png", dpi=100, bbox_inches="tight")
        plt.close(ax.figure)
        atomic_write_bytes(where.out / name, buffer.getvalue())
        written.append(where.out / name)
    return written
