"""Bad path files and options: one-line errors naming file, field and value, through
``PipePath.load`` and through the CLI (exit code non-zero, no traceback, nothing written);
and ``fpro path build`` end to end."""

import json
import subprocess
import sys

import numpy as np
import pytest

from fpro.errors import InputError
from fpro.geometry.path import PipePath

# ---------------------------------------------------------------------------- bad input

VALID = {
    "units": "mm",
    "name": "bad-input",
    "diameter": 25.0,
    "start": {"position": [0.0, 0.0, 0.0], "tangent": [0.0, 0.0, 1.0], "normal": [1.0, 0.0, 0.0]},
    "nodes": [{"s": 0.0, "kappa": 0.0, "tau": 0.0}, {"s": 20.0, "kappa": 0.01, "tau": 0.002},
              {"s": 45.0, "kappa": 0.0, "tau": 0.0}],
}


def edit(path, value=None, delete=False):
    doc = json.loads(json.dumps(VALID))
    *parents, last = path
    target = doc
    for key in parents:
        target = target[key]
    if delete:
        del target[last]
    else:
        target[last] = value
    return json.dumps(doc)


#: (case id, file text, field named in the message, value named in the message)
BAD_CASES = [
    ("non-increasing s", edit(("nodes", 2, "s"), 20.0), "nodes[2].s", "20.0"),
    ("decreasing s", edit(("nodes", 1, "s"), -3.0), "nodes[1].s", "-3.0"),
    ("first s not 0", edit(("nodes", 0, "s"), 1.5), "nodes[0].s", "1.5"),
    ("nan kappa", edit(("nodes", 1, "kappa"), float("nan")), "nodes[1].kappa", "nan"),
    ("infinite s", edit(("nodes", 2, "s"), 1e999), "nodes[2].s", "inf"),
    ("zero tangent", edit(("start", "tangent"), [0, 0, 0]), "start.tangent", "[0.0, 0.0, 0.0]"),
    ("normal not perpendicular", edit(("start", "normal"), [1.0, 0.0, 0.01]), "start.normal",
     "[1.0, 0.0, 0.01]"),
    ("zero diameter", edit(("diameter",), 0), "diameter", "0.0"),
    ("negative diameter", edit(("diameter",), -25), "diameter", "-25.0"),
    ("wrong units", edit(("units",), "m"), "units", "'m'"),
    ("missing nodes", edit(("nodes",), delete=True), "nodes", None),
    ("missing normal", edit(("start", "normal"), delete=True), "start.normal", None),
    ("missing tau", edit(("nodes", 1, "tau"), delete=True), "nodes[1].tau", None),
    ("text diameter", edit(("diameter",), "25"), "diameter", "'25'"),
    ("short position", edit(("start", "position"), [0, 0]), "start.position", "[0, 0]"),
    ("bool kappa", edit(("nodes", 1, "kappa"), True), "nodes[1].kappa", "True"),
    ("one node", edit(("nodes",), [{"s": 0, "kappa": 0, "tau": 0}]), "nodes", "1"),
    ("unknown key", edit(("thetta",), 0.1), "thetta", None),
    ("malformed JSON", json.dumps(VALID)[:-7], None, None),
    ("not an object", "[1, 2, 3]", "(top level)", "'list'"),
]


@pytest.mark.parametrize(("text", "field", "value"), [c[1:] for c in BAD_CASES],
                         ids=[c[0] for c in BAD_CASES])
def test_bad_input_names_file_field_and_value(tmp_path, text, field, value):
    file = tmp_path / "bad.json"
    file.write_text(text)
    with pytest.raises(InputError) as info:
        PipePath.load(file)
    message = str(info.value)
    assert message.startswith(str(file)) and "\n" not in message
    if field is not None:
        assert info.value.field == field
        assert f": {field}" in message
    if value is not None:
        assert f"= {value}:" in message


def test_missing_file_and_valid_file(tmp_path):
    with pytest.raises(InputError, match="file not found"):
        PipePath.load(tmp_path / "nope.json")
    (tmp_path / "ok.json").write_text(json.dumps(VALID))
    assert PipePath.load(tmp_path / "ok.json").length == 45.0




def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "fpro", "path", *map(str, args)],
                          capture_output=True, text=True, check=False)


def assert_one_line_error(result: subprocess.CompletedProcess[str], *fragments: str) -> None:
    assert result.returncode != 0
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    for fragment in fragments:
        assert fragment in lines[0]


@pytest.mark.parametrize(("text", "field", "value"), [c[1:] for c in BAD_CASES],
                         ids=[c[0] for c in BAD_CASES])
def test_bad_input_through_the_cli(tmp_path, text, field, value):
    file = tmp_path / "bad.json"
    file.write_text(text)
    out = tmp_path / "out.json"
    result = run_cli("build", file, "--out", out, "--mesh", tmp_path / "t.stl")
    fragments = [str(file)] + ([field] if field else []) + ([f"= {value}:"] if value else [])
    assert_one_line_error(result, *fragments)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.json"]


def test_missing_file_through_the_cli(tmp_path):
    result = run_cli("build", tmp_path / "nope.json", "--out", tmp_path / "out.json")
    assert_one_line_error(result, str(tmp_path / "nope.json"), "file not found")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(("option", "fragments"), [
    (("--spacing", "0"), ("--spacing = 0.0", "> 0")),
    (("--spacing", "-1"), ("--spacing = -1.0",)),
    (("--mesh", "tube.step"), ("--mesh = ", "tube.step")),
    (("--method", "euler"), ("--method = 'euler'",)),
    (("--sections", "2", "--mesh", "t.stl"), ("--sections = 2",)),
    (("--csv", "p1.igs"), ("--csv = ", "p1.igs", "must end in .csv")),
])
def test_bad_options_write_nothing(tmp_path, option, fragments):
    file = tmp_path / "in.json"
    file.write_text(json.dumps(VALID))
    option = tuple(str(tmp_path / o) if o.endswith((".stl", ".step", ".igs")) else o
                   for o in option)
    result = run_cli("build", file, "--out", tmp_path / "out.json", *option)
    assert_one_line_error(result, *fragments)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.json"]


def test_build_writes_samples_mesh_and_csv(tmp_path):
    file = tmp_path / "in.json"
    file.write_text(json.dumps(VALID))
    out, mesh, csv = tmp_path / "sub" / "out.json", tmp_path / "tube.ply", tmp_path / "axis.csv"
    result = run_cli("build", file, "--out", out, "--spacing", "0.5", "--mesh", mesh, "--csv", csv)
    assert result.returncode == 0, result.stderr
    assert str(out) in result.stdout and str(mesh) in result.stdout
    doc = json.loads(out.read_text())
    expected = PipePath.load(file).sample(0.5)
    np.testing.assert_array_equal(doc["samples"]["s"], expected.s)
    np.testing.assert_array_equal(doc["samples"]["xyz"], expected.xyz)
    np.testing.assert_array_equal(doc["samples"]["tangent"], expected.tangent)
    assert doc["samples"]["spacing"] == 0.5
    assert PipePath.load(out).length == 45.0  # the output is a valid path file again
    assert mesh.stat().st_size > 0 and len(csv.read_text().splitlines()) == expected.s.size + 1
