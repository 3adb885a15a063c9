"""``fpro train`` on the simple scene: run files, resume, and one-line errors."""

from __future__ import annotations

import csv
import json

import pytest
import typer
from typer.testing import CliRunner

from fpro.cli.train import train
from fpro.errors import FproError, InputError

pytestmark = pytest.mark.slow

app = typer.Typer()
app.command("train")(train)
app.command("other")(lambda: None)  # a second command keeps "train" a subcommand


def _invoke(*args: str):
    return CliRunner().invoke(app, ["train", *args])


COMMON = ("--scene", "simple", "--pipe", "S-1", "--num-envs", "32", "--minibatch-size", "512",
          "--no-progress")  # fmt: skip


def test_help_states_the_config_defaults():
    from fpro.agents import PPOConfig

    defaults = PPOConfig()
    output = CliRunner().invoke(app, ["train", "--help"], env={"COLUMNS": "300"}).output
    text = " ".join(output.replace("│", " ").split())
    for phrase in (f"stepped together (default {defaults.num_envs})",
                   f"per gradient step (default {defaults.minibatch_size};",
                   f"steps (default {defaults.total_steps:,})",
                   f"seed (default {defaults.seed})"):  # fmt: skip
        assert phrase in text


def test_train_writes_the_run_files_and_resumes(tmp_path):
    out = tmp_path / "run"
    result = _invoke(*COMMON, "--steps", "2048", "--algo", "fpro-n", "--out", str(out))
    assert result.exit_code == 0, result.output
    assert "best policy" in result.output
    for name in ("policy.pt", "checkpoint.pt", "progress.csv", "metrics.json"):
        assert (out / name).is_file()
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["algo"] == "fpro-n" and metrics["config"]["noise_injection"] is False
    assert metrics["identity"]["task"] == "S-1"
    # the best policy's recorded episode, with the metrics the evaluation ranked it by
    episode, best = metrics["best_episode"], metrics["best"]
    assert episode["l_align"] == pytest.approx(best["l_align"], rel=1e-6)
    assert episode["pl_mm"] == pytest.approx(best["pl_mm"], rel=1e-6)
    assert {"cfi", "mvr_percent", "end_position_error_mm", "end_angle_error_deg"} <= set(episode)

    again = CliRunner().invoke(app, ["train", "--scene", "simple", "--pipe", "S-1",
                                     "--steps", "4096", "--out", str(out), "--resume",
                                     "--no-progress"])  # fmt: skip
    assert again.exit_code == 0, again.output
    rows = list(csv.DictReader(open(out / "progress.csv")))
    assert [int(r["update"]) for r in rows] == [1, 2]
    assert json.loads((out / "metrics.json").read_text())["config"]["num_envs"] == 32


def test_fpro_r_switches_the_stage_bonus_off(tmp_path):
    out = tmp_path / "r"
    env_yaml = tmp_path / "env.yaml"
    env_yaml.write_text("n_samples: 10\nreward: {r_bonus: 5.0}\n")
    result = _invoke(*COMMON, "--steps", "2048", "--algo", "fpro-r", "--out", str(out),
                     "--env-config", str(env_yaml))  # fmt: skip
    assert result.exit_code == 0, result.output
    metrics = json.loads((out / "metrics.json").read_text())
    env = metrics["identity"]["env_config"]
    assert env["reward"]["stage_bonus"] is False
    assert env["reward"]["r_bonus"] == 5.0 and env["n_samples"] == 10
    assert metrics["config"]["noise_injection"] is True


@pytest.mark.parametrize(
    ("args", "error", "match"),
    [
        (("--algo", "ppo"), InputError, "--algo = 'ppo'"),
        (("--pipe", "nope"), InputError, "nope"),
        (("--steps", "0"), InputError, "--steps = 0"),
        (("--resume",), FproError, "no such training checkpoint"),
        (("--env-config", "missing.yaml"), InputError, "missing.yaml: file not found"),
    ],
)
def test_bad_options_are_one_line_errors(tmp_path, args, error, match):
    base = ["--scene", "simple", "--pipe", "S-1", "--out", str(tmp_path / "x"), "--no-progress"]
    result = _invoke(*base, *args)
    assert isinstance(result.exception, error)
    assert match in str(result.exception)
    assert not (tmp_path / "x" / "policy.pt").exists()


def test_step_budget_rounding_is_said_once(tmp_path):
    result = _invoke("--scene", "simple", "--pipe", "S-1", "--steps", "3000", "--num-envs", "8",
                     "--minibatch-size", "64", "--out", str(tmp_path / "r"), "--no-progress")
    assert result.exit_code == 0, result.output
    lines = [line for line in result.output.splitlines() if "steps ->" in line]
    assert len(lines) == 1
    assert lines[0].startswith("3,000 steps -> ")


def test_an_interrupted_run_exits_130_and_says_how_to_resume(tmp_path, monkeypatch):
    import fpro.agents
    from fpro.agents.interrupt import TrainingInterrupted

    def interrupted(*args, **kwargs):
        raise TrainingInterrupted(tmp_path / "r", 3, 3 * 2048)

    monkeypatch.setattr(fpro.agents, "train", interrupted)
    result = _invoke("--scene", "simple", "--pipe", "S-1", "--out", str(tmp_path / "r"),
                     "--no-progress")  # fmt: skip
    assert result.exit_code == 130
    assert "--resume" in result.output and "update 3" in result.output
