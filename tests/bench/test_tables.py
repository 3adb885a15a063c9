"""Tables and results.csv from synthetic results; the paper's numbers; result.json round trip."""

from __future__ import annotations

import csv
import io
import math

import numpy as np
import pytest

from fpro.bench import paper
from fpro.bench.store import load_result, save_result
from fpro.bench.tables import CSV_COLUMNS, NA, results_csv, table2, table3, tables
from fpro.errors import FproError
from fpro.geometry.path import PipePath, StartPose
from fpro.methods.registry import MethodResult


def _result(method: str, pipe: str, seed: int, pl: float, cfi: bool, mvr: float,
            l_align: float = 0.1, refined: dict | None = None, path=None) -> MethodResult:
    s = np.arange(0.0, 5.0)
    return MethodResult(
        method=method, pipe=pipe, seed=seed, steps=100, wall_s=1.5, path=path,
        xyz=np.c_[s, np.zeros(5), np.zeros(5)], s=s, kappa=np.full(5, 1e-3), tau=np.zeros(5),
        metrics={"pl_mm": pl, "cfi": cfi, "mvr_percent": mvr, "l_align": l_align,
                 "end_position_error_mm": 2.0, "end_angle_error_deg": 1.0, "success": cfi},
        refined=refined, progress_csv=None,
    )  # fmt: skip


def test_paper_table2_rows_average_to_its_printed_average_row():
    for method, rows in paper.TABLE2.items():
        _, pl, _, mvr = paper.TABLE3[method]
        assert np.mean([r[0] for r in rows.values()]) == pytest.approx(pl, abs=0.01)
        assert np.mean([r[2] for r in rows.values()]) == pytest.approx(mvr, abs=0.05)
        assert sum(not r[1] for r in rows.values()) == paper.TABLE3[method][2]


def test_table2_shows_mean_and_spread_over_seeds_and_the_paper_value():
    results = [_result("fpro", "Pipe-1", 0, 100.0, True, 0.0),
               _result("fpro", "Pipe-1", 1, 110.0, False, 2.0)]  # fmt: skip
    table = table2(results, ["fpro", "slpr"], ["Pipe-1"], ["slpr"], with_paper=True)
    row = dict(zip(table.header, table.rows[0], strict=True))
    assert row["FPRO PL (mm)"] == "105.0 ± 7.1 (717.5)"  # std with ddof = 1
    assert row["FPRO collisions"] == "1/2 (✓)"
    assert row["FPRO MVR (%)"] == "1.0 ± 1.4 (0.0)"
    assert row["SLPR PL (mm)"] == NA and "not available (slpr)" in table.note
    average = dict(zip(table.header, table.rows[-1], strict=True))
    assert average["Pipe"] == "Average" and average["FPRO collisions"] == "1/2 (0/8)"
    without = table2(results, ["fpro"], ["Pipe-1"], [], with_paper=False)
    assert without.rows[0][1] == "105.0 ± 7.1"


def test_table3_averages_over_pipes_per_seed_then_over_seeds():
    results = [_result("sac", "Pipe-1", 0, 100.0, True, 0.0, l_align=0.2),
               _result("sac", "Pipe-2", 0, 300.0, True, 0.0, l_align=0.4),
               _result("sac", "Pipe-1", 1, 200.0, False, 4.0, l_align=0.6),
               _result("sac", "Pipe-2", 1, 400.0, True, 0.0, l_align=0.8)]  # fmt: skip
    table = table3(results, ["sac"], ["Pipe-1", "Pipe-2"], [], with_paper=True)
    row = dict(zip(table.header, table.rows[0], strict=True))
    # seed means: PL 200 and 300; l_align 0.3 and 0.7; MVR 0 and 2
    assert row["PL (mm)"] == "250.0 ± 70.7"
    assert row["l_align"] == "0.500 ± 0.283"
    assert row["MVR (%)"] == "1.00 ± 1.41"
    assert row["collisions"] == "1/4" and row["reached port"] == "3/4"
    assert row["paper PL (mm)"] == "874.36" and row["paper collisions"] == "3/8"


def test_results_csv_has_one_row_per_run_with_refined_columns():
    refined = {"closed": True, "pl_mm": 120.0, "collision_free": True, "mvr_percent": 0.0,
               "end_position_error_mm": 0.1, "end_angle_error_deg": 0.2, "wall_s": 0.5}
    results = [_result("fpro", "S-1", 0, 100.0, True, 0.0, refined=refined),
               _result("slpr", "S-1", 0, 90.0, False, 12.5)]  # fmt: skip
    rows = list(csv.DictReader(io.StringIO(results_csv(results))))
    assert tuple(rows[0]) == CSV_COLUMNS and len(rows) == 2
    assert rows[0]["closed"] == "1" and rows[0]["refined_pl_mm"] == "120"
    assert rows[1]["cfi"] == "0" and rows[1]["closed"] == "" and rows[1]["mvr_percent"] == "12.5"
    names = [t.title for t in tables(results, ["fpro", "slpr"], ["S-1"], [], with_paper=False)]
    assert names[0].startswith("Table 2") and names[1].startswith("Table 3")
    assert names[2].startswith("Refined")


def test_result_json_round_trip(tmp_path):
    path = PipePath(np.array([0.0, 20.0, 40.0]), np.array([0.0, 0.004, 0.0]),
                    np.array([0.0, -0.001, 0.0]),
                    StartPose(np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 1.0, 0])), 25.0)
    result = _result("fpro", "S-1", 2, 41.0, True, 0.0, refined={"closed": False,
                     "pl_mm": math.nan}, path=path)  # fmt: skip
    result.kappa[1] = math.nan
    save_result(tmp_path, result, scene="simple", scene_digest="abc", budget=1000)
    back = load_result(tmp_path / "result.json")
    assert (back.method, back.pipe, back.seed, back.steps) == ("fpro", "S-1", 2, 100)
    np.testing.assert_array_equal(back.kappa, result.kappa)  # NaN survives (as null)
    np.testing.assert_array_equal(back.xyz, result.xyz)
    np.testing.assert_array_equal(back.path.nodes_kappa, path.nodes_kappa)
    assert back.metrics == result.metrics and back.refined == {"closed": False, "pl_mm": None}
    (tmp_path / "result.json").write_text("{not json")
    with pytest.raises(FproError, match="not a readable bench result"):
        load_result(tmp_path / "result.json")


def test_stated_settings_follow_the_method_defaults():
    """The preamble of tables.md states the settings the runs used: read from the configs,
    so changing a default cannot leave a stale statement behind."""
    from fpro.agents.config import PPOConfig
    from fpro.bench.runner import settings_text
    from fpro.methods.sb3 import SB3Config

    text = settings_text()
    ppo, sb3 = PPOConfig(), SB3Config()
    assert f"{ppo.num_envs} rows x the task's horizon" in text
    assert f"{ppo.update_epochs} epochs" in text
    assert f"{sb3.n_envs} rows, {sb3.gradient_steps} gradient step(s)" in text
    assert f"one per {sb3.n_envs / sb3.gradient_steps:g} environment steps" in text
