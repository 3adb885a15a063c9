"""write_report: one self-contained HTML page plus PNG figures; bad input writes nothing."""

from __future__ import annotations

import re
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread
from plotly.offline import get_plotlyjs

from fpro.errors import FproError, InputError
from fpro.report import PipeReport, die_axes_file, read_progress, write_report
from fpro.report.html import render_html
from fpro.report.model import format_metric

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
METRICS_1 = {
    "pl_mm": 280.04321, "collision_free": True, "mvr_percent": 0.0, "l_align": 0.04213,
    "end_position_error_mm": 0.1234, "end_angle_error_deg": 0.3456, "closed": True,
    "exact_min_clearance_mm": 1.5, "min_clearance_mm": 1.7, "search_pl_mm": 250.0,
    "wall_s": 12.34, "solver": "lm-7",
}
METRICS_2 = {
    "pl_mm": 1234.56, "collision_free": False, "mvr_percent": 12.5, "l_align": 0.5,
    "end_position_error_mm": 7.891, "end_angle_error_deg": 12.0, "closed": False,
    "min_clearance_mm": -0.25, "policy_seed": "policy",
}
SUMMARY_HEADERS = ["delivered", "PL (mm)", "PL / reference", "clearance (mm)", "MVR (%)",
                   "end error (mm)", "end angle (°)", "time (s)"]


class _Tables(HTMLParser):
    """Every <table> as a list of rows, each a list of cell texts."""

    def __init__(self) -> None:
        super().__init__()
        self.tables: list[list[list[str]]] = []
        self._cell: list[str] | None = None

    def handle_starttag(self, tag, attrs):
        if tag == "table":
            self.tables.append([])
        elif tag == "tr":
            self.tables[-1].append([])
        elif tag in ("td", "th"):
            self._cell = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self.tables[-1][-1].append("".join(self._cell))
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def _tables(page: str) -> list[list[list[str]]]:
    parser = _Tables()
    parser.feed(page)
    return parser.tables


def _table(page: str, index: int = 0) -> dict[str, dict[str, str]]:
    """Table ``index`` of the page as {first cell: {header: cell}}."""
    header, *rows = _tables(page)[index]
    return {row[0]: dict(zip(header, row, strict=True)) for row in rows}


@pytest.fixture(scope="module")
def full_report(tmp_path_factory, scene, path_a, path_c, program_a, progress_text):
    out = tmp_path_factory.mktemp("report")
    log = out / "progress.csv"
    log.write_text(progress_text)
    pipes = [PipeReport("P-1", path_a, program_a, METRICS_1, log),
             PipeReport("P-2 <b>", path_c, None, METRICS_2, None)]
    html_file = write_report(out / "run", pipes, scene, title="simple & run")
    return html_file, html_file.read_text(encoding="utf-8")


def test_html_is_one_self_contained_file(full_report):
    html_file, page = full_report
    assert html_file.name == "report.html"
    assert page.count(get_plotlyjs()) == 1  # the whole library, inlined once
    assert page.count("plotly.js v") == 1
    assert not re.search(r"<script[^>]*\bsrc\s*=", page, re.IGNORECASE)
    assert not re.search(r"<link[^>]*\bhref\s*=\s*[\"']?https?:", page, re.IGNORECASE)
    assert "<title>simple &amp; run</title>" in page
    # one figure per section: layout, profiles, one die program, learning curves
    ids = re.findall(r'<div id="(fpro-[^"]+)"', page)
    assert ids == ["fpro-layout", "fpro-profiles", "fpro-die-P-1", "fpro-learning"]


def test_summary_table_rows_and_values(full_report):
    _, page = full_report
    table = _table(page)
    assert list(table) == ["P-1", "P-2 <b>"]  # names escaped in HTML, shown verbatim
    assert "<td>P-2 &lt;b&gt;</td>" in page and "P-2 <b>" not in page
    one, two = table["P-1"], table["P-2 <b>"]
    assert list(one) == ["pipe", *SUMMARY_HEADERS]
    assert one["PL (mm)"] == "280.0" and two["PL (mm)"] == "1234.6"
    assert one["PL / reference"] == "1.12" and two["PL / reference"] == "—"  # 280.04 / 250
    assert one["clearance (mm)"] == "1.50" and two["clearance (mm)"] == "-0.25"  # exact first
    assert one["MVR (%)"] == "0.00" and two["MVR (%)"] == "12.50"
    assert one["end error (mm)"] == "0.123" and two["end error (mm)"] == "7.891"
    assert one["end angle (°)"] == "0.346" and two["end angle (°)"] == "12.000"
    assert (one["delivered"], two["delivered"]) == ("✓", "✗")
    assert (one["time (s)"], two["time (s)"]) == ("12.3", "—")


def test_other_metrics_behind_a_details_toggle(full_report):
    _, page = full_report
    summary, details = _tables(page)
    assert len(summary[0]) == 1 + len(SUMMARY_HEADERS) == 9  # narrow, whatever the metrics
    assert page.count("<details>") == 1
    inside = page[page.index("<details>"):page.index("</details>")]
    assert '<table class="details">' in inside and "<summary>All other metrics (7)" in inside
    rows = _table(page, 1)
    assert details[0] == ["metric", "P-1", "P-2 <b>"]  # one column per pipe
    assert list(rows) == ["collision_free", "l_align", "closed", "min_clearance_mm",
                          "search_pl_mm", "solver", "policy_seed"]  # not shown above
    assert rows["l_align"]["P-1"] == "0.04213" and rows["l_align"]["P-2 <b>"] == "0.5"
    assert rows["solver"]["P-1"] == "lm-7" and rows["solver"]["P-2 <b>"] == "—"
    assert (rows["closed"]["P-1"], rows["closed"]["P-2 <b>"]) == ("✓", "✗")


def test_pngs_beside_the_html_are_valid_images(full_report):
    html_file, page = full_report
    out = html_file.parent
    names = ["layout.png", "curvature_torsion.png", die_axes_file("P-1"), "learning_curves.png"]
    assert sorted(p.name for p in out.iterdir()) == sorted([*names, "report.html"])
    for name in names:
        data = (out / name).read_bytes()
        assert data.startswith(PNG_SIGNATURE)
        image = imread(out / name)
        assert image.ndim == 3 and min(image.shape[:2]) > 200
        assert float(image[..., :3].std()) > 0.01  # something is drawn
        assert f'href="{name}"' in page


def test_without_program_progress_or_scene(tmp_path, path_a):
    pipes = [PipeReport("lonely", path_a, None, {"pl_mm": 280.0, "closed": False}, None)]
    html_file = write_report(tmp_path, pipes)
    page = html_file.read_text(encoding="utf-8")
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "curvature_torsion.png", "layout.png", "report.html"]
    assert "No machine program." in page and "No training logs." in page
    assert re.findall(r'<div id="(fpro-[^"]+)"', page) == ["fpro-layout", "fpro-profiles"]
    assert _table(page)["lonely"]["PL / reference"] == "—"
    assert _table(page)["lonely"]["delivered"] == "—"  # collision_free unknown
    assert _table(page, 1)["closed"]["lonely"] == "✗"


def test_same_input_same_page(scene, path_a, program_a):
    pipes = [PipeReport("P-1", path_a, program_a, METRICS_1)]
    limits, colours = scene.manufacturing.limits, {"P-1": "#1f77b4"}
    first = render_html(pipes, scene, limits, {}, "t", colours)
    assert render_html(pipes, scene, limits, {}, "t", colours) == first


@pytest.mark.parametrize(
    ("pipes", "field"),
    [
        ([], "pipes"),
        ("P-1", "pipes"),
        (["not a pipe"], "pipes[0]"),
        ("dup", "pipes[1].name"),
        ("bad-closed", "pipes[0].metrics.closed"),
        ("bad-path", "pipes[0].path"),
        ("empty-name", "pipes[0].name"),
    ],
)
def test_bad_input_is_an_error_and_writes_nothing(tmp_path, path_a, pipes, field):
    cases = {
        "dup": [PipeReport("P 1", path_a), PipeReport("P_1", path_a)],  # same file name
        "bad-closed": [PipeReport("P-1", path_a, metrics={"closed": "yes"})],
        "bad-path": [PipeReport("P-1", "path.json")],  # type: ignore[arg-type]
        "empty-name": [PipeReport(" ", path_a)],
    }
    pipes = cases.get(pipes, pipes) if isinstance(pipes, str) else pipes
    out = tmp_path / "out"
    with pytest.raises(InputError) as err:
        write_report(out, pipes)
    assert err.value.field == field
    assert isinstance(err.value, FproError)
    assert not out.exists()


def test_bad_training_log_names_the_file_and_writes_nothing(tmp_path, path_a):
    out = tmp_path / "out"
    missing = tmp_path / "nope.csv"
    with pytest.raises(InputError, match="training log not found") as err:
        write_report(out, [PipeReport("P-1", path_a, progress_csv=missing)])
    assert err.value.file == str(missing)
    assert not out.exists()

    bad = tmp_path / "bad.csv"
    bad.write_text("steps,return\n1,2\n")
    with pytest.raises(InputError, match="needs the columns steps, mean_return"):
        write_report(out, [PipeReport("P-1", path_a, progress_csv=bad)])
    bad.write_text("steps,mean_return\n1,2\n2,oops\n")
    with pytest.raises(InputError) as err:
        write_report(out, [PipeReport("P-1", path_a, progress_csv=bad)])
    assert (err.value.field, err.value.value) == ("line 3.mean_return", "oops")
    bad.write_text("steps,mean_return\n")
    with pytest.raises(InputError, match="no data rows"):
        write_report(out, [PipeReport("P-1", path_a, progress_csv=bad)])
    assert not out.exists()


def test_out_dir_that_is_a_file(tmp_path, path_a):
    target = tmp_path / "file"
    target.write_text("x")
    with pytest.raises(InputError, match="not a folder"):
        write_report(target, [PipeReport("P-1", path_a)])
    assert target.read_text() == "x"


def test_read_progress_columns(tmp_path: Path, progress_text):
    log = tmp_path / "progress.csv"
    log.write_text(progress_text)
    progress = read_progress(log)
    assert set(progress.columns) == {"steps", "mean_return", "success_rate", "best_l_align",
                                     "eval_return"}  # "update" is not plotted
    np.testing.assert_array_equal(progress.columns["steps"], [4096, 8192, 12288])
    np.testing.assert_array_equal(progress.columns["mean_return"], [-40.5, -20.25, -5.125])
    assert progress.columns["eval_return"][0] == -38
    assert np.isnan(progress.columns["eval_return"][1:]).all()  # empty cell and "nan"


@pytest.mark.parametrize(
    ("value", "spec", "text"),
    [(True, "", "✓"), (np.bool_(False), "", "✗"), (None, ".2f", "—"), (float("nan"), ".2f", "—"),
     (3, ".2f", "3"), (np.float32(0.5), ".3f", "0.500"), (1234567.0, ".6g", "1.23457e+06"),
     ("text", "", "text"), ([1, 2], "", "[1, 2]")],
)
def test_format_metric(value, spec, text):
    assert format_metric(value, spec) == text
