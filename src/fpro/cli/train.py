"""``fpro train``: train the FPRO-PPO agent on one pipe task of a scene."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any

import typer

from fpro.errors import InputError

ALGOS = ("fpro", "fpro-n", "fpro-r")


def _default_out(scene: str, pipe: str, algo: str, seed: int) -> Path:
    return Path("out") / "train" / Path(scene).stem / pipe / f"{algo}-seed{seed}"


def _settings(
    out: Path, resume: bool, given: dict[str, Any], algo: str | None,
    config_file: Path | None, env_file: Path | None, sets: list[str],
) -> tuple[Any, Any]:
    """(PPOConfig, EnvConfig): the defaults (or the resumed run's), then the --config
    file, --env-config, the options given and the --set overrides, in that order."""
    from fpro.agents.config import ALGO_SWITCHES
    from fpro.agents.policy import identity_env_config
    from fpro.agents.run_config import load_run_config
    from fpro.agents.trainer import read_run
    from fpro.env.config import EnvConfig

    base: dict[str, dict[str, Any]] = {}
    if resume:
        stored, identity = read_run(out)
        env = identity_env_config(identity)
        base = {"ppo": stored.model_dump(), "env": env.model_dump()}
    if env_file is not None:
        base["env"] = EnvConfig.from_yaml(env_file).model_dump()
    flags = [f"ppo.{k}={v}" for k, v in given.items() if v is not None]
    if algo is not None:
        flags += [f"ppo.{k}={str(v).lower()}" for k, v in ALGO_SWITCHES[algo].items()]
    try:
        return load_run_config(config_file, [*flags, *sets], base=base)
    except InputError as exc:  # name a bad flag as the user typed it
        name = (exc.field or "").removeprefix("ppo.")
        if given.get(name) is not None:
            option = {"total_steps": "steps"}.get(name, name).replace("_", "-")
            raise InputError(exc.reason, field=f"--{option}", value=exc.value) from None
        raise


def train(
    scene: Annotated[str, typer.Option(help="Built-in scene name or scene file.")],
    pipe: Annotated[str, typer.Option(help="Pipe task of the scene to route.")],
    algo: Annotated[
        str | None,
        typer.Option(help="fpro (default), fpro-n (no noise injection), fpro-r (no stage bonus)."),
    ] = None,
    steps: Annotated[
        int | None, typer.Option(help="Environment steps (default 4,000,000).")
    ] = None,
    seed: Annotated[int | None, typer.Option(help="Random seed (default 0).")] = None,
    out: Annotated[Path | None, typer.Option(help="Run folder (default: see above).")] = None,
    resume: Annotated[bool, typer.Option(help="Continue the run checkpointed in --out.")] = False,
    num_envs: Annotated[
        int | None, typer.Option(help="Episodes stepped together (default 32).")
    ] = None,
    minibatch_size: Annotated[
        int | None, typer.Option(help="Samples per gradient step (default 1024; Table 1: 64).")
    ] = None,
    env_config: Annotated[
        Path | None,
        typer.Option(help="YAML of environment settings (EnvConfig); --algo sets stage_bonus."),
    ] = None,
    config: Annotated[
        Path | None,
        typer.Option(
            "--config",
            help="YAML run file with sections ppo (PPOConfig) and env (EnvConfig); "
            "docs/training.md lists every field.",
        ),
    ] = None,
    set_: Annotated[
        list[str] | None,
        typer.Option(
            "--set",
            help="Override one setting, KEY=VALUE, e.g. noise_alpha=0.05 or "
            "env.reward.preset=paper (repeatable; applied last).",
        ),
    ] = None,
    progress: Annotated[bool, typer.Option(help="Show the progress bar.")] = True,
) -> None:
    """Train FPRO-PPO; write OUT/policy.pt (best policy), progress.csv, metrics.json.

    OUT defaults to out/train/SCENE/PIPE/ALGO-seedK. Ctrl-C (or SIGTERM) finishes the
    update in flight, writes a checkpoint and exits with code 130; --resume continues it
    exactly. Exit code 2: a user error.
    """
    from fpro.agents import train as train_agent

    if algo is not None and algo not in ALGOS:
        raise InputError(f"choose one of {', '.join(ALGOS)}", field="--algo", value=algo)
    if out is None:
        if resume:
            raise InputError("name the run folder to resume", field="--out")
        out = _default_out(scene, pipe, algo or "fpro", seed or 0)
    given = {
        "total_steps": steps,
        "seed": seed,
        "num_envs": num_envs,
        "minibatch_size": minibatch_size,
    }
    ppo, env = _settings(out, resume, given, algo, config, env_config, list(set_ or []))
    from fpro.agents.interrupt import INTERRUPTED_EXIT_CODE, TrainingInterrupted

    try:
        result = train_agent(scene, pipe, ppo, out, resume=resume, progress=progress,
                             env_config=env,
                             notify=lambda line: typer.echo(line, err=True))  # fmt: skip
    except TrainingInterrupted as exc:
        typer.echo(str(exc), err=True)
        raise typer.Exit(code=INTERRUPTED_EXIT_CODE) from None
    best = result.best
    pl = best.get("pl_mm", math.nan)
    typer.echo(
        f"{scene}/{pipe} {ppo.algo}: {result.steps:,} steps in {result.wall_s:.1f} s "
        f"({result.steps_per_s:,.0f} steps/s); best policy (update {best['update']}): "
        f"success {best['success']:.2f}, l_align {best['l_align']:.4f}, "
        f"end angle {best.get('end_angle_deg', math.nan):.1f} deg, PL {pl:.1f} mm"
    )
    typer.echo(f"wrote {result.policy_file}, {out / 'progress.csv'}, {out / 'metrics.json'}")
