"""``fpro route``: policy rollout, exact port closure and the per-pipe outputs (issue 5)."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from fpro.agents import PPOConfig, train
from fpro.cli import main
from fpro.geometry.path import PipePath
from fpro.manufacturing.program import CSV_COLUMNS
from fpro.route import METRICS_FILE, find_policy

pytestmark = pytest.mark.slow

METRIC_KEYS = {"pl_mm", "collision_free", "mvr_percent", "l_align", "end_position_error_mm",
               "end_angle_error_deg", "closed"}


@pytest.fixture(scope="module")
def policy_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("policy")
    config = PPOConfig(total_steps=4 * 32 * 64, num_envs=32, minibatch_size=512,
                       update_epochs=5, torch_threads=1, seed=0)  # fmt: skip
    train("simple", "S-1", config, out, progress=False)
    return out


@pytest.fixture(scope="module")
def routed(policy_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("route")
    with pytest.raises(SystemExit) as exit_info:
        main(["route", "--scene", "simple", "--pipe", "S-1", "--policy", str(policy_dir),
              "--out", str(out)])
    # exit code 1: the pipe was routed and written but not delivered (not closed)
    assert exit_info.value.code in (0, 1, None)
    (out / "exit_code").write_text(str(exit_info.value.code or 0))
    return out


def test_route_writes_every_output_of_the_pipe(routed):
    folder = routed / "S-1"
    for name in ("path.json", "program.csv", "program.json", "program.png", "pipe.stl",
                 METRICS_FILE):
        assert (folder / name).stat().st_size > 0, name
    assert (routed / "report.html").stat().st_size > 0
    with open(folder / "program.csv", newline="") as handle:
        assert next(csv.reader(handle)) == list(CSV_COLUMNS)


def test_metrics_are_consistent_with_the_delivered_path(routed):
    from fpro.scene import load_scene

    metrics = json.loads((routed / "S-1" / METRICS_FILE).read_text())
    assert METRIC_KEYS <= metrics.keys()
    path = PipePath.load(routed / "S-1" / "path.json")
    task = load_scene("simple").tasks["S-1"]
    end_err = float(np.linalg.norm(path.end_position - task.target.position))
    assert end_err == pytest.approx(metrics["end_position_error_mm"], abs=1e-6)
    assert path.length == pytest.approx(metrics["pl_mm"], rel=1e-9)
    # the delivered pipe starts on the start port and is straight at both ends
    assert np.allclose(path.start.position, task.start.position)
    assert path.nodes_kappa[0] == path.nodes_tau[0] == 0.0
    assert path.nodes_kappa[-1] == path.nodes_tau[-1] == 0.0
    delivered = metrics["closed"] and metrics["collision_free"]
    assert int((routed / "exit_code").read_text()) == (0 if delivered else 1)
    if metrics["closed"]:
        assert metrics["end_position_error_mm"] <= 0.5
        assert metrics["end_angle_error_deg"] <= 0.5
        assert metrics["collision_free"] and metrics["mvr_percent"] == 0.0


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "fpro", *args], capture_output=True,
                          text=True, check=False)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--scene", "simple", "--pipe", "S-9"], "S-9"),
        (["--scene", "simple", "--pipe", "S-1", "--all"], "--all"),
        (["--scene", "simple", "--pipe", "S-1", "--policy", "/nonexistent/policy.pt"],
         "/nonexistent/policy.pt"),
        (["--scene", "nosuchscene", "--all"], "nosuchscene"),
    ],
)
def test_bad_route_input_is_one_line_and_writes_nothing(tmp_path, args, needle):
    out = tmp_path / "out"
    result = run_cli("route", *args, "--out", str(out))
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert needle in result.stderr
    assert not out.exists()


def test_missing_shipped_policy_names_the_training_command():
    from fpro.errors import FproError

    with pytest.raises(FproError, match="fpro train --scene simple --pipe S-1"):
        find_policy(None, "simple", "S-1")


def test_foreign_file_as_policy_is_a_clear_error(tmp_path):
    bogus = tmp_path / "policy.pt"
    bogus.write_bytes(b"not a checkpoint")
    result = run_cli("route", "--scene", "simple", "--pipe", "S-1", "--policy", str(bogus),
                     "--out", str(tmp_path / "out"))
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert str(bogus) in result.stderr


def test_a_policy_for_another_task_is_refused(policy_dir, capsys):
    from fpro.agents import load_policy

    assert load_policy(policy_dir / "policy.pt").identity["task_fingerprint"]
    with pytest.raises(SystemExit) as exit_info:
        main(["route", "--scene", "simple", "--pipe", "S-2", "--policy", str(policy_dir),
              "--out", str(policy_dir / "other")])
    assert exit_info.value.code not in (0, None)
    err = capsys.readouterr().err
    assert "trained for task 'S-1'" in err and "'S-2'" in err and "Traceback" not in err
    assert not (policy_dir / "other" / "S-2").exists()


def test_force_routes_with_a_policy_for_another_task_and_warns(policy_dir, tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["route", "--scene", "simple", "--pipe", "S-2", "--policy", str(policy_dir),
              "--out", str(tmp_path), "--force", "--samples", "0"])
    assert exit_info.value.code in (0, 1, None)  # routed: delivered or not
    assert "warning:" in capsys.readouterr().err
    assert (tmp_path / "S-2" / "metrics.json").is_file()


def test_a_run_that_delivers_nothing_leaves_no_earlier_layout_step(tmp_path):
    from fpro.route_all import LAYOUT_STEP, _write_step

    (tmp_path / LAYOUT_STEP).write_text("an earlier run's pipes")
    assert _write_step(tmp_path, [], print) is None
    assert not (tmp_path / LAYOUT_STEP).exists()


def test_a_port_inside_the_tube_radius_is_named_before_routing(tmp_path):
    from fpro.scene import load_field, scene_from_dict
    from fpro.scene.ports import task_port_problems

    doc = {"name": "tight", "bounds": {"min": [0, 0, 0], "max": [300, 200, 200]},
           "resolution": 10,
           "obstacles": [{"type": "box", "name": "wall", "position": [20, 100, 100],
                          "size": [20, 200, 200]}],
           "ports": [{"name": "a", "position": [36, 100, 100], "direction": [1, 0, 0]},
                     {"name": "b", "position": [280, 100, 100], "direction": [-1, 0, 0]}],
           "pipes": [{"name": "p", "start": "a", "target": "b", "diameter": 20}]}  # fmt: skip
    scene = scene_from_dict(doc)
    (problem,) = task_port_problems(load_field(scene, use_cache=False), scene.tasks["p"])
    assert problem.startswith("port 'a' lies 6.0 mm from an obstacle, inside the tube radius")
