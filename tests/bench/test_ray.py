"""Bench jobs as Ray tasks: the same seeds give the same numbers as the sequential path.

The task function itself (``run_packed`` -> ``install_run``) is tested without Ray; the
Ray test needs the dist extra and is skipped without it.
"""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from fpro.bench.ray_runner import run_packed
from fpro.bench.runner import BenchSpec, run_bench
from fpro.bench.store import RESULT_FILE, install_run, load_result, run_dir
from fpro.scene import load_scene

pytestmark = pytest.mark.slow

#: Seed-dependent and cheap: SLPR's NURBS learner and SAC before its first update.
METHODS = ("slpr", "sac")
STEPS = 2_000


def _rows(store: Path) -> list[dict[str, str]]:
    with open(store / "results.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    for r in rows:
        del r["wall_s"], r["refine_wall_s"]
    return rows


def _spec(out: Path, **kw: object) -> BenchSpec:
    return BenchSpec(scene="simple", out=out, methods=METHODS, pipes=("S-1",),
                     seed_list=(0, 1), steps=STEPS, **kw)  # type: ignore[arg-type]  # fmt: skip


def test_a_packed_run_installed_equals_the_run_in_place(tmp_path):
    run_bench(_spec(tmp_path / "seq"), progress=False, notify=lambda line: None)
    scene = load_scene("simple")
    for method in METHODS:
        for seed in (0, 1):
            final = run_dir(tmp_path / "packed", method, "S-1", seed)
            assert install_run(final, data=run_packed(scene, method, "S-1", seed, STEPS))
            here = load_result(final / RESULT_FILE)
            there = load_result(run_dir(tmp_path / "seq", method, "S-1", seed) / RESULT_FILE)
            assert here.metrics == there.metrics
            assert (here.kappa == there.kappa).all() or here.kappa.size == 0
    rows = _rows(tmp_path / "seq")
    assert rows[0]["pl_mm"] != rows[1]["pl_mm"]  # the seed matters: the check is not vacuous


def test_two_ray_workers_give_the_sequential_numbers(tmp_path):
    pytest.importorskip("ray")
    seq = run_bench(_spec(tmp_path / "seq"), progress=False, notify=lambda line: None)
    par = run_bench(_spec(tmp_path / "ray", workers=2), progress=False,
                    notify=lambda line: None)  # fmt: skip
    assert len(seq.ran) == len(par.ran) == 4 and not par.failed
    assert _rows(tmp_path / "ray") == _rows(tmp_path / "seq")
    assert not list((tmp_path / "ray").rglob("*.claim"))  # every claim released
    assert not [p for p in (tmp_path / "ray").rglob(".seed*")]  # no temporaries left


def test_a_failing_ray_task_is_reported_and_releases_its_claim(tmp_path, monkeypatch):
    pytest.importorskip("ray")
    from fpro.methods import registry

    # registered in this process only: the workers' registry lacks it, so the task raises
    monkeypatch.setitem(registry.METHODS, "driver-only", registry.METHODS["search"])
    spec = BenchSpec(scene="simple", out=tmp_path, methods=("driver-only", "search"),
                     pipes=("S-1",), seed_list=(0,), steps=1, workers=2)  # fmt: skip
    outcome = run_bench(spec, progress=False, notify=lambda line: None)
    assert outcome.ran == [("search", "S-1", 0)]
    assert [(key, why) for key, why in outcome.failed] == [
        (("driver-only", "S-1", 0), "KeyError: 'driver-only'")]
    assert not list(tmp_path.rglob("*.claim"))
    assert not (run_dir(tmp_path, "driver-only", "S-1", 0)).exists()  # nothing half-written
