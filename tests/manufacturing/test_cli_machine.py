"""``fpro machine`` end to end on a hand-written path file, and its bad-input handling."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from fpro.cli.machine import machine
from fpro.errors import InputError
from fpro.manufacturing.program import CSV_COLUMNS

HEADER = "t_s,z_mm,x_mm,y_mm,a_deg,b_deg,vz_mm_s,vx_mm_s,vy_mm_s,va_deg_s,vb_deg_s"
PATH_DOC = {
    "units": "mm",
    "name": "hand-written",
    "diameter": 25.0,
    "start": {"position": [0, 0, 0], "tangent": [0, 0, 1], "normal": [1, 0, 0]},
    "nodes": [
        {"s": 0.0, "kappa": 0.0, "tau": 0.0},
        {"s": 40.0, "kappa": 0.006, "tau": 0.002},
        {"s": 90.0, "kappa": 0.009, "tau": -0.001},
        {"s": 150.0, "kappa": 0.004, "tau": 0.001},
        {"s": 200.0, "kappa": 0.0, "tau": 0.0},
    ],
}


@pytest.fixture
def path_file(tmp_path):
    file = tmp_path / "pipe.json"
    file.write_text(json.dumps(PATH_DOC))
    return file


def run_cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "fpro", "machine", *map(str, args)],
        capture_output=True,
        text=True,
        check=False,
    )


def invoke(*args):
    """Run the command in-process; user mistakes come back as ``result.exception``."""
    app = typer.Typer()
    app.command()(machine)
    return CliRunner().invoke(app, [str(a) for a in args])


def test_machine_writes_the_three_files(path_file, tmp_path):
    out = tmp_path / "prog"
    result = run_cli(path_file, "--out", out, "--springback", "1.05", "--A0", "35")
    assert result.returncode == 0, result.stderr
    for name in ("program.csv", "program.json", "program.png"):
        assert f"wrote {out / name}" in result.stdout
    assert sorted(p.name for p in out.iterdir()) == ["program.csv", "program.json", "program.png"]
    lines = (out / "program.csv").read_text().splitlines()
    assert lines[0] == HEADER == ",".join(CSV_COLUMNS)
    rows = np.array(list(csv.reader(lines[1:])), dtype=float)
    assert rows.shape == (201, 11)  # 200 mm at 1 mm spacing, nodes included
    np.testing.assert_allclose(rows[:, 6], 1.5, rtol=1e-9)  # constant feed
    assert np.all(np.diff(rows[:, 0]) > 0)
    doc = json.loads((out / "program.json").read_text())
    assert doc["path_name"] == "hand-written" and doc["path_length_mm"] == 200.0
    assert (doc["k"], doc["A0_mm"], doc["v_z_mm_s"], doc["R_min_mm"]) == (1.5, 35.0, 1.5, 100.0)
    assert doc["springback"] == 1.05 and doc["radius_form"] == "helix"
    assert doc["sample_count"] == 201 and doc["mvr_percent"] == 0.0
    peak_va = np.max(np.abs(rows[:, 9]))
    assert doc["peaks"]["velocity"]["a_deg_s"] == pytest.approx(peak_va, rel=1e-9)


def test_missing_file_is_one_line_and_exit_2(tmp_path):
    out = tmp_path / "prog"
    result = run_cli(tmp_path / "nope.json", "--out", out)
    assert result.returncode == 2
    assert result.stderr.strip().count("\n") == 0
    assert "nope.json: file not found" in result.stderr
    assert "Traceback" not in result.stderr
    assert not out.exists()


@pytest.mark.parametrize(
    ("options", "needle"),
    [
        (["--vz", "0"], "--vz = 0.0: must be a finite number > 0"),
        (["--k", "-1"], "--k = -1.0"),
        (["--A0", "inf"], "--A0 = inf"),
        (["--spacing", "0"], "--spacing = 0.0"),
        (["--springback", "nan"], "--springback = nan"),
        (["--R-min", "0"], "--R-min = 0.0"),
        (["--radius-form", "spiral"], "--radius-form = 'spiral'"),
        (["--k", "5"], "k*A0/R at s = "),  # die bound fails: no arcsin
    ],
)
def test_bad_options_are_one_line_errors_and_write_nothing(path_file, tmp_path, options, needle):
    out = tmp_path / "prog"
    result = invoke(path_file, "--out", out, *options)
    assert isinstance(result.exception, InputError), result.output
    message = str(result.exception)
    assert needle in message and "\n" not in message
    assert not out.exists()


def test_bad_path_file_names_file_and_field(tmp_path):
    doc = json.loads(json.dumps(PATH_DOC))
    doc["nodes"][2]["kappa"] = -0.001
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    result = invoke(bad, "--out", tmp_path / "prog")
    assert isinstance(result.exception, InputError)
    assert str(result.exception).startswith(f"{bad}: nodes[2].kappa = -0.001")
    assert not (tmp_path / "prog").exists()


def test_allow_violations_writes_and_reports(path_file, tmp_path):
    out = tmp_path / "prog"
    result = invoke(path_file, "--out", out, "--k", "5", "--allow-violations")
    assert result.exit_code == 0, result.output
    doc = json.loads((out / "program.json").read_text())
    die = [v for v in doc["violations"] if v["rule"] == "die_size"]
    assert die and doc["mvr_percent"] > 0.0 and doc["allow_violations"] is True


def test_scene_settings_are_the_defaults_and_options_override_them(path_file, tmp_path):
    import yaml

    from fpro.scene import load_scene

    spec = load_scene("simple").spec.model_dump(mode="json")
    spec["manufacturing"] = {"v_z_mm_s": 12.0, "A0_mm": 30.0,
                             "axes": {"ab_speed_deg_s": 10.0}}  # fmt: skip
    scene_file = tmp_path / "machine.yaml"
    scene_file.write_text(yaml.safe_dump(spec))
    out = tmp_path / "prog"
    result = invoke(path_file, "--out", out, "--scene", scene_file, "--A0", "35")
    assert result.exit_code == 0, result.output
    doc = json.loads((out / "program.json").read_text())
    assert doc["v_z_mm_s"] == 12.0 and doc["A0_mm"] == 35.0  # the option wins
    assert doc["axis_limits"]["ab_speed_deg_s"] == 10.0
    assert doc["axis_limit_ratio"] <= 1.0 + 1e-3 and doc["manufacturable"]
    assert doc["peaks"]["velocity"]["b_deg_s"] <= 10.0 * (1.0 + 1e-3)
