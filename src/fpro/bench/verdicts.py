"""The paper's claims on its comparisons (Sections 4.2-4.3) checked against a bench's runs.

Each claim gets a verdict from the measured raw routes, never from the paper's numbers:

- a *comparison* ("FPRO's l_align is lower than SAC's") is paired by seed: for each seed
  both methods ran, the mean over the pipes both ran with that seed (as Table 3). It is
  ``held`` when it holds on every seed, ``held on the mean only`` when the mean over the
  seeds holds but some seed does not, else ``not held``; one seed is a direction, not a
  verdict, and the rows say how many seeds they rest on;
- a *count* ("FPRO's raw routes are collision-free") is over all runs: ``held`` or
  ``not held``;
- a claim whose methods were not run is ``not tested``.
A claim against several methods takes the weakest of its verdicts.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from fpro.bench import paper
from fpro.bench.tables import Table
from fpro.methods.result import MethodResult

HELD = "held"
MEAN_ONLY = "held on the mean only"
NOT_HELD = "not held"
NOT_TESTED = "not tested"
_ORDER = (HELD, MEAN_ONLY, NOT_HELD)

RL_BASELINES = ("td3", "sac", "ppg")
ABLATIONS = ("fpro-n", "fpro-r")
CARTESIAN = ("slpr", "m-slpr")


def _by_seed(results: Sequence[MethodResult], method: str, key: str,
             pipes: Sequence[str]) -> dict[int, dict[str, float]]:
    """seed -> pipe -> finite value of ``metrics[key]`` for one method."""
    out: dict[int, dict[str, float]] = {}
    for r in results:
        value = r.metrics.get(key)
        if r.method != method or r.pipe not in pipes or value is None:
            continue
        if math.isfinite(float(value)):
            out.setdefault(r.seed, {})[r.pipe] = float(value)
    return out


def _paired_means(results: Sequence[MethodResult], a: str, b: str, key: str,
                  pipes: Sequence[str]) -> list[tuple[float, float]]:
    """Per seed both ran: (mean of a, mean of b) over the pipes both ran with that seed."""
    va, vb = _by_seed(results, a, key, pipes), _by_seed(results, b, key, pipes)
    pairs = []
    for seed in sorted(set(va) & set(vb)):
        common = sorted(set(va[seed]) & set(vb[seed]))
        if common:
            pairs.append((float(np.mean([va[seed][p] for p in common])),
                          float(np.mean([vb[seed][p] for p in common]))))
    return pairs


def compare(results: Sequence[MethodResult], a: str, b: str, key: str,
            pipes: Sequence[str]) -> tuple[str, str]:
    """Verdict and measured text for "``a``'s ``key`` is lower than ``b``'s"."""
    pairs = _paired_means(results, a, b, key, pipes)
    if not pairs:
        ran = {r.method for r in results if r.pipe in pipes}
        missing = [_label(m) for m in (a, b) if m not in ran]
        if not missing:
            return NOT_TESTED, f"no seed and pipe with both {_label(a)} and {_label(b)}"
        return NOT_TESTED, f"{' and '.join(missing)}: not run"
    wins = sum(x < y for x, y in pairs)
    mean_a, mean_b = np.mean([x for x, _ in pairs]), np.mean([y for _, y in pairs])
    verdict = HELD if wins == len(pairs) else MEAN_ONLY if mean_a < mean_b else NOT_HELD
    spec = ".1f" if key == "pl_mm" else ".3f"
    text = (f"{_label(a)} {format(mean_a, spec)} vs {_label(b)} {format(mean_b, spec)}, "
            f"lower on {wins}/{len(pairs)} seeds")
    return verdict, text


def _runs(results: Sequence[MethodResult], method: str,
          pipes: Sequence[str]) -> list[MethodResult]:
    return [r for r in results if r.method == method and r.pipe in pipes]


def _collisions(runs: Sequence[MethodResult]) -> int:
    return sum(not bool(r.metrics.get("cfi")) for r in runs)


def _mvr(runs: Sequence[MethodResult]) -> float:
    values = [float(r.metrics.get("mvr_percent") or 0.0) for r in runs]
    return float(np.mean(values)) if values else math.nan


def _label(method: str) -> str:
    return paper.LABELS.get(method, method)


def _weakest(verdicts: Sequence[str]) -> str:
    tested = [v for v in verdicts if v != NOT_TESTED]
    if not tested:
        return NOT_TESTED
    return max(tested, key=_ORDER.index)


Check = Callable[[Sequence[MethodResult], Sequence[str]], tuple[str, str]]


def _against(others: Sequence[str], key: str) -> Check:
    """FPRO's ``key`` lower than each of ``others``'."""
    def check(results: Sequence[MethodResult], pipes: Sequence[str]) -> tuple[str, str]:
        found = [compare(results, "fpro", m, key, pipes) for m in others]
        return _weakest([v for v, _ in found]), "; ".join(t for _, t in found)
    return check


def _collision_free(methods: Sequence[str]) -> Check:
    def check(results: Sequence[MethodResult], pipes: Sequence[str]) -> tuple[str, str]:
        verdicts, texts = [], []
        for m in methods:
            runs = _runs(results, m, pipes)
            if not runs:
                verdicts.append(NOT_TESTED)
                continue
            hits, mvr = _collisions(runs), _mvr(runs)
            verdicts.append(HELD if hits == 0 and mvr == 0.0 else NOT_HELD)
            texts.append(f"{_label(m)} {hits}/{len(runs)} runs collide, MVR {mvr:.2f} %")
        return _weakest(verdicts), "; ".join(texts) or "not run"
    return check


def _cartesian_violate(results: Sequence[MethodResult], pipes: Sequence[str]) -> tuple[str, str]:
    fpro = _runs(results, "fpro", pipes)
    verdicts, texts = [], []
    if fpro:
        texts.append(f"FPRO MVR {_mvr(fpro):.2f} %")
    for m in CARTESIAN:
        runs = _runs(results, m, pipes)
        if not runs or not fpro:
            verdicts.append(NOT_TESTED)
            continue
        verdicts.append(HELD if _mvr(fpro) == 0.0 < _mvr(runs) else NOT_HELD)
        texts.append(f"{_label(m)} {_mvr(runs):.2f} %")
    return _weakest(verdicts), ", ".join(texts) or "not run"


def _no_more_collisions(results: Sequence[MethodResult], pipes: Sequence[str]) -> tuple[str, str]:
    fpro = _runs(results, "fpro", pipes)
    verdicts, texts = [], []
    for m in RL_BASELINES:
        runs = _runs(results, m, pipes)
        if not runs or not fpro:
            verdicts.append(NOT_TESTED)
            continue
        ok = (_collisions(fpro) / len(fpro) <= _collisions(runs) / len(runs)
              and _mvr(fpro) <= _mvr(runs))
        verdicts.append(HELD if ok else NOT_HELD)
        texts.append(f"{_label(m)} {_collisions(runs)}/{len(runs)}, MVR {_mvr(runs):.2f} %")
    if fpro:
        texts.insert(0, f"FPRO {_collisions(fpro)}/{len(fpro)} runs collide, "
                        f"MVR {_mvr(fpro):.2f} %")
    return _weakest(verdicts), "; ".join(texts) or "not run"


def _slpr_shortest(results: Sequence[MethodResult], pipes: Sequence[str]) -> tuple[str, str]:
    first = compare(results, "slpr", "m-slpr", "pl_mm", pipes)
    second = compare(results, "m-slpr", "fpro", "pl_mm", pipes)
    return _weakest([first[0], second[0]]), f"{first[1]}; {second[1]}"


#: (paper section, claim, check) in the paper's order.
CLAIMS: tuple[tuple[str, str, Check], ...] = (
    ("4.2", "FPRO's routes are collision-free with MVR 0 on every pipe",
     _collision_free(("fpro",))),
    ("4.2", "The Cartesian routers break the bending-radius limit (MVR > 0), FPRO does not",
     _cartesian_violate),
    ("4.2", "Mean PL: SLPR < m-SLPR < FPRO", _slpr_shortest),
    ("4.3", "FPRO's l_align is lower than TD3's, SAC's and PPG's",
     _against(RL_BASELINES, "l_align")),
    ("4.3", "FPRO's PL is shorter than TD3's, SAC's and PPG's", _against(RL_BASELINES, "pl_mm")),
    ("4.3", "FPRO collides no more often and has no higher MVR than TD3, SAC and PPG",
     _no_more_collisions),
    ("4.3", "The ablations FPRO-N and FPRO-R have a higher l_align than FPRO",
     _against(ABLATIONS, "l_align")),
    ("4.3", "The ablations' paths are longer than FPRO's", _against(ABLATIONS, "pl_mm")),
    ("4.3", "The ablations are collision-free with MVR 0", _collision_free(ABLATIONS)),
)  # fmt: skip


def claims_table(results: Sequence[MethodResult], pipes: Sequence[str]) -> Table:
    """One row per claim of ``CLAIMS``: section, claim, what was measured, verdict."""
    rows = []
    for section, claim, check in CLAIMS:
        verdict, measured = check(results, pipes)
        rows.append((section, claim, measured, verdict))
    seeds = sorted({r.seed for r in results})
    note = (f"Raw routes, {len(seeds)} seed(s) ({', '.join(map(str, seeds))}). Comparisons "
            "pair the seeds: per seed, each method's mean over the pipes both ran; held = on "
            "every seed, held on the mean only = the mean over seeds but not every seed. "
            "Counts are over all runs. Checked by fpro.bench.verdicts from these runs.")
    if len(seeds) < 2:
        note += " With one seed a verdict is a direction, not a result over seeds."
    return Table("The paper's claims", ("section", "claim", "measured", "verdict"),
                 tuple(rows), note)
