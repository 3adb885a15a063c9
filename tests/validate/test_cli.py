"""``fpro scan simulate`` and ``fpro validate`` end to end: outputs, exit codes, bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from fpro.cli import scan as scan_cli
from fpro.cli import validate as validate_cli
from fpro.errors import FproError
from fpro.validate.cloud import load_cloud, write_cloud
from fpro.validate.polyline import Polyline
from fpro.validate.report import FILES

from .conftest import curved_design, straight_design

app = typer.Typer()
app.add_typer(scan_cli.app, name="scan")
app.command("validate")(validate_cli.validate)


def invoke(*args: str) -> tuple[int, str]:
    """Run like ``fpro.cli.main``: a user mistake (FproError) is exit 2 and one line."""
    result = CliRunner().invoke(app, [str(a) for a in args])
    if isinstance(result.exception, FproError):
        return 2, str(result.exception)
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise result.exception
    return result.exit_code, result.output


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("cli")
    design = root / "design.json"
    curved_design().save(design)
    straight = root / "straight.json"
    straight_design().save(straight)
    scan = root / "scan.ply"
    code, out = invoke(
        "scan", "simulate", "--design", design, "--out", scan, "--seed", 7,
        "--kappa-factor", 0.93, "--points", 60000, "--occlusion", 0.2,
    )  # fmt: skip
    assert code == 0, out
    return {"root": root, "design": design, "straight": straight, "scan": scan}


def test_simulate_writes_cloud_and_truth(files):
    scan = files["scan"]
    truth = json.loads(scan.with_suffix(".truth.json").read_text())
    axis = np.loadtxt(scan.with_suffix(".axis.csv"), delimiter=",", skiprows=1)
    assert truth["config"]["kappa_factor"] == 0.93 and truth["radius_mm"] == 12.5
    assert axis.shape[1] == 4 and axis[-1, 0] == pytest.approx(1080.0, abs=0.5)
    assert truth["points"] == 60000 + round(0.01 * 60000 / 0.99)


def test_validate_fails_7_percent_springback_and_writes_everything(files):
    # the scan's pipe was made with 7 % springback (kappa factor 0.93): it passes the
    # Frechet check (<= the diameter) but not the default tolerance (1 mm axis deviation)
    out = files["root"] / "res"
    code, text = invoke("validate", "--design", files["design"], "--scan", files["scan"],
                        "--out", out)  # fmt: skip
    assert code == 1, text
    assert "Complete pipe (with transitions)" in text and "Core pipe" in text
    assert sorted(p.name for p in out.iterdir()) == sorted(FILES)
    m = json.loads((out / "metrics.json").read_text())
    assert m["pass"] is False
    failed = {c["name"] for c in m["checks"] if not c["pass"]}
    assert failed == {"core max deviation"}, failed
    check = next(c for c in m["checks"] if c["name"] == "core max deviation")
    assert check["limit"] == 1.0 and check["value"] > 20.0
    # the report names the springback and the corrected program
    assert f"make the next one with: fpro machine {files['design']}" in text
    hint = next(line for line in text.splitlines() if line.startswith("the pipe springs back"))
    assert f"--springback {m['springback']['K']:.4f}" in hint
    assert m["radius"]["measured_mm"] == pytest.approx(12.5, abs=0.3)
    sb = m["springback"]
    assert sb["K"] == pytest.approx(1 / 0.93, rel=0.05)
    assert (
        sb["command"].startswith("fpro machine ") and f"--springback {sb['K']:.4f}" in sb["command"]
    )
    assert m["trim"]["start_mm"] == pytest.approx(40.0, abs=3.0)
    assert m["trim"]["end_mm"] == pytest.approx(40.0, abs=3.0)
    # Trimming the transitions only removes deviation: the core is at least as similar.
    assert m["core"]["lcss"] >= m["complete"]["lcss"]
    assert m["core"]["frechet_mm"] <= m["complete"]["frechet_mm"]
    assert m["core"]["edr"] <= m["complete"]["edr"]
    assert (out / "deviation.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    html = (out / "deviation.html").read_text()
    assert "Plotly.newPlot" in html and "<script src=" not in html  # self-contained
    axis = np.loadtxt(out / "axis.csv", delimiter=",", skiprows=1)
    assert axis[:, 4].max() == pytest.approx(m["complete"]["max_deviation_mm"], rel=1e-3)


def test_a_scan_of_the_design_itself_passes(files):
    scan = files["root"] / "exact.ply"
    code, out = invoke("scan", "simulate", "--design", files["design"], "--out", scan,
                       "--seed", 2, "--kappa-factor", 1.0, "--tau-factor", 1.0,
                       "--points", 60000, "--occlusion", 0.2, "--noise", 0.2)  # fmt: skip
    assert code == 0, out
    code, text = invoke("validate", "--design", files["design"], "--scan", scan,
                        "--out", files["root"] / "exact")  # fmt: skip
    assert code == 0, text
    m = json.loads((files["root"] / "exact" / "metrics.json").read_text())
    assert m["pass"] is True and m["core"]["max_deviation_mm"] <= 0.3  # of a 1 mm tolerance
    assert "make the next one with" not in text


@pytest.mark.parametrize(("options", "code"), [
    (("--acceptance", "paper"), 0),  # Table 4's LCSS and FD alone pass a 7 % springback
    (("--tolerance-mm", 30), 0),
    (("--tolerance-mm", 20), 1),
    (("--acceptance", "paper", "--max-frechet", 20), 1),
])  # fmt: skip
def test_acceptance_presets_and_tolerance(files, options, code):
    out = files["root"] / f"acc-{'-'.join(map(str, options))}"
    got, text = invoke("validate", "--design", files["design"], "--scan", files["scan"],
                       "--out", out, *options)  # fmt: skip
    assert got == code, text
    m = json.loads((out / "metrics.json").read_text())
    names = {c["name"] for c in m["checks"]}
    assert ("core max deviation" in names) is (options[0] == "--tolerance-mm")


@pytest.mark.parametrize(("options", "needle"), [
    (("--tolerance-mm", 1, "--max-deviation", 2), "--max-deviation"),
    (("--acceptance", "lax"), "--acceptance"),
    (("--tolerance-mm", -1), "--tolerance-mm"),
])  # fmt: skip
def test_bad_acceptance_options_are_one_line_errors(files, tmp_path, options, needle):
    got, text = invoke("validate", "--design", files["design"], "--scan", files["scan"],
                       "--out", tmp_path / "o", *options)  # fmt: skip
    assert got == 2 and needle in text and "\n" not in text
    assert not (tmp_path / "o").exists()


def test_tight_tolerance_is_a_measured_fail_with_exit_1(files):
    out = files["root"] / "tight"
    code, text = invoke("validate", "--design", files["design"], "--scan", files["scan"],
                        "--out", out, "--max-frechet", 0.5, "--trim-start", 10,
                        "--trim-end", "auto")  # fmt: skip
    assert code == 1
    m = json.loads((out / "metrics.json").read_text())
    assert m["pass"] is False and m["trim"]["start_mm"] == 10.0
    assert any(c["name"] == "core FD" and not c["pass"] for c in m["checks"])
    assert "FAIL  core FD" in text


def test_scan_of_another_pipe_fails_registration(files):
    out = files["root"] / "other"
    code, _ = invoke("validate", "--design", files["straight"], "--scan", files["scan"],
                     "--out", out)  # fmt: skip
    assert code == 1
    m = json.loads((out / "metrics.json").read_text())
    failed = {c["name"] for c in m["checks"] if not c["pass"]}
    assert "registration inliers" in failed


def test_scan_in_metres_is_named(files):
    cloud = load_cloud(files["scan"]).points / 1000.0
    metres = files["root"] / "metres.ply"
    write_cloud(metres, cloud)
    out = files["root"] / "m"
    code, text = invoke("validate", "--design", files["design"], "--scan", metres, "--out", out)
    assert code == 2 and "metres" in text and "convert it to millimetres" in text
    assert not out.exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--scan", "missing.ply"], "file not found"),
        (["--scan", "scan.obj"], "unsupported scan format"),
        (["--design", "missing.json"], "file not found"),
        (["--tolerance", "-1"], "--tolerance"),
        (["--trim-start", "abc"], "--trim-start"),
        (["--trim-start", "5000"], "leaves no core"),
        (["--check-on", "middle"], "--check-on"),
    ],
)
def test_bad_input_is_exit_2_and_writes_nothing(files, args, message):
    out = files["root"] / "bad"
    base = {"--design": str(files["design"]), "--scan": str(files["scan"]), "--out": str(out)}
    extra = dict(zip(args[::2], args[1::2], strict=True))
    for key in ("--scan", "--design"):
        if key in extra:
            extra[key] = str(files["root"] / extra[key])
    merged = {**base, **extra}
    code, text = invoke("validate", *[v for kv in merged.items() for v in kv])
    assert code == 2 and message in text, text
    assert not out.exists()


def test_not_a_tube_is_exit_2(files):
    rng = np.random.default_rng(0)
    box = files["root"] / "box.xyz"
    write_cloud(box, rng.uniform(0, 400, (20_000, 3)))
    code, text = invoke("validate", "--design", files["design"], "--scan", box, "--out",
                        files["root"] / "box")  # fmt: skip
    assert code == 2 and "not a tube of diameter 25 mm" in text


def test_real_entry_point_prints_one_line_and_exits_2(files, tmp_path):
    bad = tmp_path / "bad.ply"
    bad.write_text("garbage")
    proc = subprocess.run(
        [sys.executable, "-m", "fpro", "validate", "--design", str(files["design"]), "--scan",
         str(bad), "--out", str(tmp_path / "o")],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "corrupt PLY" in proc.stderr
    assert not (tmp_path / "o").exists()


def test_yaml_config_with_command_line_overrides(files):
    cfg = files["root"] / "validate.yaml"
    cfg.write_text("spacing_mm: 4.0\nchecks:\n  min_lcss: 0.99\n  max_frechet_mm: 0.5\n")
    out = files["root"] / "cfg"
    code, _ = invoke(
        "validate", "--design", files["design"], "--scan", files["scan"], "--out", out,
        "--config", cfg, "--max-frechet", 40, "--max-deviation", 40,
    )  # fmt: skip
    settings = json.loads((out / "metrics.json").read_text())["settings"]
    assert code == 0
    assert settings["spacing_mm"] == 4.0 and settings["checks"]["min_lcss"] == 0.99
    assert settings["checks"]["max_frechet_mm"] == 40.0  # the command line wins
    bad = files["root"] / "bad.yaml"
    bad.write_text("checks:\n  min_lcss: 2\n")
    code, text = invoke("validate", "--design", files["design"], "--scan", files["scan"],
                        "--out", files["root"] / "cfg2", "--config", bad)  # fmt: skip
    assert code == 2 and "bad.yaml: checks.min_lcss = 2" in text


def test_simulate_config_and_bad_option(files):
    cfg = files["root"] / "sim.yaml"
    cfg.write_text("n_points: 3000\nnoise_mm: 0.5\n")
    out = files["root"] / "small.xyz"
    code, _ = invoke("scan", "simulate", "--design", files["design"], "--out", out,
                     "--config", cfg, "--points", 2000)  # fmt: skip
    truth = json.loads(out.with_suffix(".truth.json").read_text())
    assert code == 0 and truth["config"]["noise_mm"] == 0.5 and truth["points"] == 2020
    code, text = invoke("scan", "simulate", "--design", files["design"], "--out",
                        files["root"] / "x.ply", "--occlusion", 0.95)  # fmt: skip
    assert code == 2 and "--occlusion" in text
    assert not (files["root"] / "x.ply").exists()
    code, text = invoke("scan", "simulate", "--design", files["design"], "--out",
                        files["root"] / "x.obj")  # fmt: skip
    assert code == 2 and "unsupported cloud format" in text


def test_partial_scan_is_a_measured_coverage_fail(files):
    cloud = load_cloud(files["scan"]).points
    truth = np.loadtxt(files["scan"].with_suffix(".axis.csv"), delimiter=",", skiprows=1)
    s = Polyline(truth[:, 1:]).closest(cloud).s
    half = files["root"] / "half.ply"
    write_cloud(half, cloud[s < 500.0])  # the scanner saw only the first 500 mm
    out = files["root"] / "half"
    code, text = invoke("validate", "--design", files["design"], "--scan", half, "--out", out)
    assert code == 1, text
    m = json.loads((out / "metrics.json").read_text())
    failed = {c["name"] for c in m["checks"] if not c["pass"]}
    assert "coverage" in failed and m["trim"]["coverage"] < 0.6
