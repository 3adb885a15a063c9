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


def _config(out: Path, resume: bool, given: dict[str, Any], algo: str | None) -> Any:
    """The PPOConfig: Table 1 defaults (or the resumed run's) with the options given."""
    from pydantic import ValidationError

    from fpro.agents.config import ALGO_SWITCHES, PPOConfig
    from fpro.agents.trainer import read_run

    base = read_run(out)[0].model_dump() if resume else PPOConfig().model_dump()
    updates = {k: v for k, v in given.items() if v is not None}
    if algo is not None:
        updates.update(ALGO_SWITCHES[algo])
    try:
        return PPOConfig(**{**base, **updates})
    except ValidationError as exc:
        err = exc.errors()[0]
        name = str(err["loc"][0]) if err["loc"] else "config"
        option = {"total_steps": "steps"}.get(name, name).replace("_", "-")
        raise InputError(err["msg"], field=f"--{option}", value=err.get("input")) from None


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
        int | None, typer.Option(help="Episodes stepped together (default 256).")
    ] = None,
    minibatch_size: Annotated[
        int | None, typer.Option(help="Samples per gradient step (default 4096; Table 1: 64).")
    ] = None,
    env_config: Annotated[
        Path | None,
        typer.Option(help="YAML of environment settings (EnvConfig); --algo sets stage_bonus."),
    ] = None,
    progress: Annotated[bool, typer.Option(help="Show the progress bar.")] = True,
) -> None:
    """Train FPRO-PPO; write OUT/policy.pt (best policy), progress.csv, metrics.json.

    OUT defaults to out/train/SCENE/PIPE/ALGO-seedK.
    """
    from fpro.agents import train as train_agent
    from fpro.env.config import EnvConfig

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
    config = _config(out, resume, given, algo)
    env = EnvConfig.from_yaml(env_config) if env_config is not None else None
    result = train_agent(scene, pipe, config, out, resume=resume, progress=progress, env_config=env)
    best = result.best
    pl = best.get("pl_mm", math.nan)
    typer.echo(
        f"{scene}/{pipe} {config.algo}: {result.steps:,} steps in {result.wall_s:.1f} s "
        f"({result.steps_per_s:,.0f} steps/s); best policy (update {best['update']}): "
        f"success {best['success']:.2f}, l_align {best['l_align']:.4f}, PL {pl:.1f} mm"
    )
    typer.echo(f"wrote {result.policy_file}, {out / 'progress.csv'}, {out / 'metrics.json'}")
