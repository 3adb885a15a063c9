"""``fpro route --all`` routes the layout (layout.json, layout.stl, the gap table);
``--independent`` routes each pipe on its own."""

from __future__ import annotations

import importlib.util
import json

import pytest
import yaml

from fpro.cli import main

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def scene_file(tmp_path_factory, two_pipe_scene_module):
    path = tmp_path_factory.mktemp("scene") / "cross.yaml"
    path.write_text(yaml.safe_dump(two_pipe_scene_module(
        [300, 20, 165], [300, 480, 165], [0, 1, 0], [0, -1, 0])))  # fmt: skip
    return path


def _route(*args: str) -> int:
    with pytest.raises(SystemExit) as exit_info:
        main(["route", *args])
    return exit_info.value.code or 0


def test_route_all_is_a_layout_and_prints_the_gaps(scene_file, tmp_path, capsys):
    assert _route("--scene", str(scene_file), "--all", "--method", "search",
                  "--out", str(tmp_path)) == 0  # fmt: skip
    out = capsys.readouterr().out
    assert "pairwise surface gaps" in out and "P-1         P-2" in out
    doc = json.loads((tmp_path / "layout.json").read_text())
    assert doc["delivered_count"] == 2 and doc["all_gaps_held"] and doc["min_gap_mm"] >= 5.0
    assert (tmp_path / "layout.stl").read_text().count("endsolid") == 2
    assert (tmp_path / "P-2" / "path.json").is_file()
    # the delivered centre lines as one STEP, linked from the report with the other files
    if importlib.util.find_spec("OCP") is not None:
        from fpro.cad import occ

        names = [name for name, _ in occ.read_named_shapes(tmp_path / "layout.step")]
        assert names == ["P-1 centre line", "P-2 centre line"], names
        assert "layout.step" in out
    html = (tmp_path / "report.html").read_text()
    for file in ("layout.stl", "layout.json", "P-1/path.json", "P-2/program.csv"):
        assert f'href="{file}" download' in html, file
    # the pair's gap as layout.json has it, in the report's gap table
    pair = doc["pairs"][0]
    row = (f"<tr><td>P-1</td><td>P-2</td><td>{pair['gap_mm']:.2f}</td>"
           f"<td>{pair['required_mm']:.2f}</td><td>yes</td></tr>")
    assert "Pairwise surface gaps" in html and row in html


def test_independent_keeps_per_pipe_routing(scene_file, tmp_path, capsys):
    assert _route("--scene", str(scene_file), "--all", "--independent", "--method", "search",
                  "--out", str(tmp_path)) == 0  # fmt: skip
    out = capsys.readouterr().out
    # the gaps are measured and shown (in the report too), not arranged: no layout files
    assert "pipes routed each on its own" in out and "P-1         P-2" in out
    assert "  program  time s" in out  # the summary says whether each program can be bent
    assert "Pairwise surface gaps" in (tmp_path / "report.html").read_text()
    assert not (tmp_path / "layout.json").exists()
    assert (tmp_path / "P-1" / "path.json").is_file() and (tmp_path / "P-2" / "path.json").is_file()
