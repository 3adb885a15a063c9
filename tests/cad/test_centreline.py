"""An existing design's centre line (STEP, CSV) into fpro machine through the fitter."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fpro.cad.centreline import chain, read_centre_line
from fpro.cad.export import ExportOptions, export
from fpro.cli import main
from fpro.errors import InputError


def test_fpro_csv_is_read_by_its_x_y_z_columns(arcs, tmp_path):
    file = tmp_path / "axis.csv"
    export([arcs], "csv", file, ExportOptions(spacing=2.0))
    np.testing.assert_allclose(read_centre_line(file), arcs.sample(2.0).xyz)


def test_edges_in_any_order_and_direction_chain_into_one_line():
    line = np.linspace([0.0, 0.0, 0.0], [30.0, 0.0, 0.0], 31)
    pieces = [line[20:][::-1], line[:11], line[10:21]]
    np.testing.assert_allclose(chain(pieces, file="x.step"), line[::-1])  # as the first runs
    np.testing.assert_allclose(chain(pieces[1:] + pieces[:1], file="x.step"), line)
    with pytest.raises(InputError, match="do not form one connected centre line"):
        chain([line[:10], line[12:]], file="x.step")


def test_machine_takes_a_step_centre_line(arcs, tmp_path, capsys):
    pytest.importorskip("OCP")
    design = tmp_path / "design.step"
    export([arcs], "step", design)
    out = tmp_path / "program"
    with pytest.raises(SystemExit) as exit_:
        main(["machine", str(design), "--out", str(out)])
    assert exit_.value.code == 0
    text = capsys.readouterr().out
    assert f"{design}: fitted" in text and "max distance" in text
    distance = float(text.split("max distance ")[1].split(" mm")[0])
    # R 125 and 200 arcs lie within the default R_min = 100, but the design twists its
    # plane on a straight, which no node may (Eq. 11 and the torsion cone |tau| <= 2 kappa,
    # docs/refinement.md): the fit twists inside the bends instead, 2.2 mm off at worst
    # (1.4 mm without the cone)
    assert distance < 3.0
    program = json.loads((out / "program.json").read_text())
    assert program  # the die program of the fitted path was written


def test_machine_refuses_an_unknown_centre_line_suffix(tmp_path, capsys):
    bad = tmp_path / "axis.dxf"
    bad.write_text("0\n")
    with pytest.raises(SystemExit) as exit_:
        main(["machine", str(bad), "--out", str(tmp_path / "p")])
    assert exit_.value.code == 2
    assert "a centre line is a .step" in capsys.readouterr().err
    assert not (tmp_path / "p").exists()
