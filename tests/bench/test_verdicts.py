"""Verdicts on the paper's claims from synthetic runs: paired by seed, weakest wins."""

from __future__ import annotations

import numpy as np

from fpro.bench.verdicts import HELD, MEAN_ONLY, NOT_HELD, NOT_TESTED, claims_table, compare
from fpro.methods.result import MethodResult

PIPES = ("Pipe-1", "Pipe-2")


def _run(method: str, pipe: str, seed: int, l_align: float = 0.1, pl: float = 500.0,
         cfi: bool = True, mvr: float = 0.0) -> MethodResult:
    s = np.arange(0.0, 5.0)
    return MethodResult(
        method=method, pipe=pipe, seed=seed, steps=100, wall_s=1.0, path=None, xyz=None, s=s,
        kappa=np.zeros(5), tau=np.zeros(5), refined=None, progress_csv=None,
        metrics={"pl_mm": pl, "cfi": cfi, "mvr_percent": mvr, "l_align": l_align,
                 "success": cfi},
    )  # fmt: skip


def _pair(a_values: list[float], b_values: list[float]) -> list[MethodResult]:
    """Method fpro and sac, one l_align per seed on both pipes."""
    runs = []
    for seed, (a, b) in enumerate(zip(a_values, b_values, strict=True)):
        runs += [_run("fpro", p, seed, l_align=a) for p in PIPES]
        runs += [_run("sac", p, seed, l_align=b) for p in PIPES]
    return runs


def test_compare_is_held_only_when_lower_on_every_seed():
    assert compare(_pair([0.1, 0.2, 0.1], [0.3, 0.3, 0.2]), "fpro", "sac", "l_align",
                   PIPES)[0] == HELD
    verdict, text = compare(_pair([0.1, 0.4, 0.1], [0.3, 0.3, 0.3]), "fpro", "sac",
                            "l_align", PIPES)
    assert verdict == MEAN_ONLY and "lower on 2/3 seeds" in text
    assert compare(_pair([0.5, 0.1], [0.3, 0.2]), "fpro", "sac", "l_align",
                   PIPES)[0] == NOT_HELD
    assert compare(_pair([0.1], [0.3]), "fpro", "td3", "l_align", PIPES)[0] == NOT_TESTED


def test_compare_pairs_only_the_pipes_both_methods_ran_with_a_seed():
    # sac lacks Pipe-2, where fpro is poor: on Pipe-1 alone fpro is lower.
    runs = [_run("fpro", "Pipe-1", 0, l_align=0.1), _run("fpro", "Pipe-2", 0, l_align=9.0),
            _run("sac", "Pipe-1", 0, l_align=0.2)]
    verdict, text = compare(runs, "fpro", "sac", "l_align", PIPES)
    assert verdict == HELD and "FPRO 0.100 vs SAC 0.200" in text


def _table(runs: list[MethodResult]) -> dict[str, tuple[str, str]]:
    table = claims_table(runs, PIPES)
    return {row[1]: (row[2], row[3]) for row in table.rows}


def test_a_claim_against_several_methods_takes_its_weakest_verdict():
    runs = _pair([0.1, 0.1], [0.3, 0.3])  # fpro beats sac on both seeds
    runs += [_run("ppg", p, k, l_align=0.05) for p in PIPES for k in (0, 1)]  # ppg beats fpro
    rows = _table(runs)
    measured, verdict = rows["FPRO's l_align is lower than TD3's, SAC's and PPG's"]
    assert verdict == NOT_HELD and "TD3: not run" in measured
    assert rows["The ablations FPRO-N and FPRO-R have a higher l_align than FPRO"][1] == \
        NOT_TESTED


def test_counting_claims_use_every_run():
    runs = [_run("fpro", p, k) for p in PIPES for k in (0, 1)]
    runs += [_run("slpr", p, 0, mvr=40.0) for p in PIPES]
    runs += [_run("m-slpr", p, 0, mvr=0.0) for p in PIPES]
    rows = _table(runs)
    assert rows["FPRO's routes are collision-free with MVR 0 on every pipe"][1] == HELD
    # m-SLPR keeps the limit here, so the Cartesian claim fails.
    assert rows["The Cartesian routers break the bending-radius limit (MVR > 0), FPRO "
                "does not"][1] == NOT_HELD
    runs.append(_run("fpro", "Pipe-1", 2, cfi=False))
    measured, verdict = _table(runs)["FPRO's routes are collision-free with MVR 0 on every "
                                     "pipe"]
    assert verdict == NOT_HELD and "1/5 runs collide" in measured
