"""Bend tables: straights and exact arcs are reproduced; free-form sections are flagged."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fpro.cad.export import export
from fpro.cad.lra import bend_table, parse_bend_table


def test_straights_and_exact_arcs_are_reproduced_within_0_01_mm(arcs, tmp_path):
    file = tmp_path / "pipe.lra"
    export([arcs], "lra", file)
    table = parse_bend_table(file.read_text(), file=str(file))  # what the shop reads
    assert len(table.bends) == 2
    first, second = table.bends
    assert (first.L, second.L, table.last_straight) == pytest.approx((50, 80, 40), abs=1e-5)
    assert [math.degrees(b.A) for b in table.bends] == pytest.approx([90, 60], abs=1e-5)
    assert [b.clr for b in table.bends] == pytest.approx([125, 200], abs=1e-3)
    assert math.degrees(second.R) == pytest.approx(math.degrees(0.8), abs=1e-4)  # τ·L twist
    assert {b.kind for b in table.bends} == {"arc"}
    s = np.linspace(0.0, arcs.length, 3001)
    assert np.linalg.norm(table.points(s) - arcs.sample_at(s).xyz, axis=1).max() <= 0.01
    text = file.read_text()
    assert "approximation error" in text and "free-form sections: none" in text


def test_a_free_form_pipe_is_flagged_with_its_error(aeroengine_paths):
    path = aeroengine_paths[0]
    table = bend_table(path)
    assert table.free_form  # the routed pipe bends with torsion: no exact arcs
    assert table.length == pytest.approx(path.length, abs=1e-9)
    s = np.linspace(0.0, path.length, 2001)
    measured = np.linalg.norm(table.points(s) - path.sample_at(s).xyz, axis=1).max()
    assert table.error_mm == pytest.approx(measured, rel=0.05)  # the stated error is real
    assert table.error_mm > 0.01
    assert all(b.error_mm > 0.01 for b in table.bends if b.kind == "free-form")
