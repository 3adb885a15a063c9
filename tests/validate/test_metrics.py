"""LCSS, Fréchet, DTW and EDR: hand-computed cases, a plain-Python reference, libraries."""

from __future__ import annotations

import math

import numpy as np
import pytest
import similaritymeasures
from dtaidistance import dtw_ndim

from fpro.validate.metrics import dtw, edr, frechet, lcss_ratio, similarity


def _d(a, b):
    return math.dist(a, b)


def ref_tables(a, b, eps):
    """Full-table textbook recursions (Eiter-Mannila, Sakoe-Chiba style, Vlachos, Chen)."""
    n, m = len(a), len(b)
    inf = float("inf")
    F = [[inf] * m for _ in range(n)]
    C = [[inf] * (m + 1) for _ in range(n + 1)]
    C[0][0] = 0.0
    L = [[0] * (m + 1) for _ in range(n + 1)]
    E = [[i + j if i == 0 or j == 0 else 0 for j in range(m + 1)] for i in range(n + 1)]
    for i in range(n):
        for j in range(m):
            d = _d(a[i], b[j])
            if i == 0 and j == 0:
                F[i][j] = d
            else:
                prev = min(
                    F[i - 1][j] if i else inf,
                    F[i][j - 1] if j else inf,
                    F[i - 1][j - 1] if i and j else inf,
                )
                F[i][j] = max(d, prev)
            C[i + 1][j + 1] = d + min(C[i][j + 1], C[i + 1][j], C[i][j])
            L[i + 1][j + 1] = L[i][j] + 1 if d <= eps else max(L[i][j + 1], L[i + 1][j])
            sub = 0 if d <= eps else 1
            E[i + 1][j + 1] = min(E[i][j] + sub, E[i][j + 1] + 1, E[i + 1][j] + 1)
    return F[n - 1][m - 1], C[n][m], L[n][m] / min(n, m), E[n][m]


def test_hand_computed_case():
    # a = 0, 1, 2 and b = 0, 2 on the x axis: distances [[0, 2], [1, 1], [2, 0]].
    a = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]])
    b = np.array([[0.0, 0, 0], [2, 0, 0]])
    assert frechet(a, b) == pytest.approx(1.0)  # a1 must be leashed to b0 or b1: 1
    assert dtw(a, b) == pytest.approx(1.0)  # path (0,0) (1,0) (2,1): 0 + 1 + 0
    assert lcss_ratio(a, b, 0.5) == pytest.approx(1.0)  # a0~b0, a2~b1; 2 / min(3, 2)
    assert edr(a, b, 0.5) == 1  # delete a1
    assert lcss_ratio(a, b, 1e-3) == pytest.approx(1.0)
    assert edr(a, b, 0.0) == 1
    # Shift b by 0.8 in y: nothing matches within 0.5, everything within 2.5.
    b2 = b + np.array([0.0, 0.8, 0.0])
    assert lcss_ratio(a, b2, 0.5) == 0.0
    assert edr(a, b2, 0.5) == 3  # 2 substitutions + 1 deletion
    assert lcss_ratio(a, b2, 2.5) == 1.0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_matches_plain_python_reference(seed):
    rng = np.random.default_rng(seed)
    a = np.cumsum(rng.normal(size=(int(rng.integers(5, 30)), 3)), axis=0)
    b = np.cumsum(rng.normal(size=(int(rng.integers(5, 30)), 3)), axis=0)
    eps = 1.5
    f, c, lc, e = ref_tables(a.tolist(), b.tolist(), eps)
    assert frechet(a, b) == pytest.approx(f, rel=1e-12)
    assert dtw(a, b) == pytest.approx(c, rel=1e-12)
    assert lcss_ratio(a, b, eps) == pytest.approx(lc)
    assert edr(a, b, eps) == e


@pytest.mark.parametrize("seed", [3, 4])
def test_matches_similaritymeasures_and_dtaidistance(seed):
    rng = np.random.default_rng(seed)
    a = np.cumsum(rng.normal(size=(80, 3)), axis=0)
    b = np.cumsum(rng.normal(size=(60, 3)), axis=0)
    assert frechet(a, b) == pytest.approx(similaritymeasures.frechet_dist(a, b), rel=1e-12)
    assert dtw(a, b) == pytest.approx(similaritymeasures.dtw(a, b)[0], rel=1e-12)
    # dtaidistance's default is sqrt(sum of squared distances); "euclidean" is our sum.
    ref = dtw_ndim.distance(a, b, inner_dist="euclidean")
    assert dtw(a, b) == pytest.approx(ref, rel=1e-9)


def test_properties_on_curves():
    t = np.linspace(0, 2 * np.pi, 200)
    a = np.stack([100 * np.cos(t), 100 * np.sin(t), 10 * t], axis=1)
    same = similarity(a, a, 1.0, 1.0)
    assert (same.lcss, same.frechet_mm, same.dtw_mm, same.edr) == (1.0, 0.0, 0.0, 0)
    b = a + np.array([0.0, 0.0, 3.0])
    sim = similarity(a, b, 5.0, 2.0)
    # Couplings pair the first points (3 mm apart) and the index coupling never exceeds 3.
    assert sim.frechet_mm == pytest.approx(3.0)
    assert sim.dtw_mm <= 3.0 * len(a) + 1e-9
    assert sim.lcss == 1.0
    assert sim.edr > 0  # at 2 mm most points differ
    # Symmetric measures.
    assert frechet(a, b[::2]) == pytest.approx(frechet(b[::2], a))
    assert dtw(a, b[::2]) == pytest.approx(dtw(b[::2], a))
    # LCSS grows and EDR shrinks with the tolerance.
    tols = [0.5, 1.0, 2.0, 3.5, 5.0]
    l_vals = [lcss_ratio(a, b[::3], e) for e in tols]
    e_vals = [edr(a, b[::3], e) for e in tols]
    assert l_vals == sorted(l_vals) and e_vals == sorted(e_vals, reverse=True)


def test_rejects_bad_shapes():
    with pytest.raises(ValueError):
        frechet(np.zeros((0, 3)), np.zeros((2, 3)))
    with pytest.raises(ValueError):
        dtw(np.zeros((3, 2)), np.zeros((2, 3)))
