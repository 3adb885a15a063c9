"""``fpro bench`` on the simple scene with tiny budgets: files, columns, resume, errors."""

from __future__ import annotations

import csv
import dataclasses
import subprocess
import sys

import pytest
import typer
from typer.testing import CliRunner

from fpro.bench.runner import BenchSpec, run_bench, run_dir
from fpro.bench.store import RESULT_FILE
from fpro.bench.tables import CSV_COLUMNS
from fpro.cli.bench import bench
from fpro.errors import FproError
from fpro.methods.registry import METHODS

pytestmark = pytest.mark.slow

#: Tiny budgets: one PPO update (16,384 steps) for FPRO and PPG, SAC without updates.
STEPS = 2_000


def test_bench_writes_results_tables_figures_and_resumes(tmp_path):
    spec = BenchSpec(scene="simple", out=tmp_path, methods=("fpro", "ppg", "sac"),
                     pipes=("S-1",), seeds=1, steps=STEPS)  # fmt: skip
    lines: list[str] = []
    first = run_bench(spec, progress=False, notify=lines.append)
    assert len(first.ran) == 3 and not first.skipped
    with open(tmp_path / "results.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert tuple(rows[0]) == CSV_COLUMNS
    # rows in the methods' canonical order (ALL_METHODS), whatever order they ran in
    assert [(r["method"], r["pipe"], r["seed"]) for r in rows] == [
        ("fpro", "S-1", "0"), ("sac", "S-1", "0"), ("ppg", "S-1", "0")]
    assert all(r["closed"] in ("0", "1") and float(r["pl_mm"]) > 0 for r in rows)
    text = (tmp_path / "tables.md").read_text()
    assert "Table 2" in text and "Table 3" in text and "Refined" in text
    assert "### The paper's claims" in text and "| 4.3 | FPRO's l_align is lower" in text
    assert "2,000 environment steps per run" in text
    for label in ("| FPRO |", "| PPG |", "| SAC |"):
        assert label in text
    for name in ("layout_fpro.png", "curvature.png", "torsion.png", "learning_curves.png"):
        assert (tmp_path / name).read_bytes()[:4] == b"\x89PNG"
    assert "data:image/png;base64" in (tmp_path / "report.html").read_text()

    stamps = {k: (run_dir(tmp_path, *k) / RESULT_FILE).stat().st_mtime_ns for k in first.ran}
    again = run_bench(spec, progress=False, notify=lines.append)
    assert not again.ran and sorted(again.skipped) == sorted(first.ran)
    assert {k: (run_dir(tmp_path, *k) / RESULT_FILE).stat().st_mtime_ns for k in first.ran} \
        == stamps
    assert (tmp_path / "results.csv").read_text().count("\n") == 4

    # the CLI on the same folder: everything skipped, one summary line
    app = typer.Typer()
    app.command("bench")(bench)
    app.command("other")(lambda: None)
    result = CliRunner().invoke(app, ["bench", "--scene", "simple", "--methods", "fpro,ppg,sac",
                                      "--pipes", "S-1", "--seeds", "1", "--steps", str(STEPS),
                                      "--out", str(tmp_path), "--no-progress"])  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "0 runs done, 3 skipped" in result.output

    # another budget in the same folder is refused, not silently reused
    with pytest.raises(FproError, match=r"the same scene .* --steps 2000, not 'simple' with"):
        run_bench(dataclasses.replace(spec, steps=4_000), progress=False)


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "fpro", "bench", *args], capture_output=True,
                          text=True, check=False)  # fmt: skip


def test_unknown_method_and_pipe_are_one_line_errors(tmp_path):
    result = _cli("--scene", "simple", "--methods", "fpro,nope", "--out", str(tmp_path))
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        "error: --methods = 'nope': unknown method (known: fpro, fpro-n, fpro-r, sac, td3, "
        "ppg, slpr, m-slpr, search)"]
    result = _cli("--scene", "simple", "--pipes", "S-9", "--out", str(tmp_path))
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        "error: --pipes = 'S-9': no such pipe in simple (known: S-1, S-2)"]
    assert not any(tmp_path.iterdir())  # nothing written


def test_methods_not_registered_are_reported_not_run(tmp_path, monkeypatch):
    monkeypatch.delitem(METHODS, "search", raising=False)
    lines: list[str] = []
    spec = BenchSpec(scene="simple", out=tmp_path, methods=("search",), pipes=("S-1",), seeds=1,
                     steps=STEPS)  # fmt: skip
    outcome = run_bench(spec, progress=False, notify=lines.append)
    assert outcome.unavailable == ["search"] and not outcome.ran
    assert any("search: not available" in line for line in lines)
    assert "| search | n/a |" in (tmp_path / "tables.md").read_text()


@pytest.mark.parametrize("method", ["slpr", "m-slpr", "search"])
def test_one_bench_row_of_each_cartesian_method(method, tmp_path):
    if method not in METHODS:
        pytest.skip(f"{method} is not registered (its module is missing)")
    spec = BenchSpec(scene="simple", out=tmp_path, methods=(method,), pipes=("S-1",), seeds=1,
                     steps=STEPS)  # fmt: skip
    outcome = run_bench(spec, progress=False, notify=lambda line: None)
    assert len(outcome.ran) == 1
    with open(tmp_path / "results.csv", newline="") as handle:
        (row,) = list(csv.DictReader(handle))
    assert row["method"] == method and float(row["pl_mm"]) > 0 and row["cfi"] in ("0", "1")
    assert 0.0 <= float(row["mvr_percent"]) <= 100.0
    assert (tmp_path / f"layout_{method}.png").is_file()


def test_bench_exits_1_naming_a_method_that_could_not_run(tmp_path, monkeypatch):
    import typer
    from typer.testing import CliRunner

    from fpro.cli.bench import bench

    monkeypatch.delitem(METHODS, "search", raising=False)
    app = typer.Typer()
    app.command("bench")(bench)
    app.command("other")(lambda: None)  # keeps "bench" a subcommand
    result = CliRunner().invoke(app, ["bench", "--scene", "simple", "--methods", "search",
                                      "--pipes", "S-1", "--seeds", "1", "--out", str(tmp_path),
                                      "--no-progress"])  # fmt: skip
    assert result.exit_code == 1
    assert "not run: search" in result.output
