"""Similarity of two axis curves (Section 4.4, Table 4): LCSS, Fréchet, DTW and EDR.

The paper names the four measures (ref. [40]) without formulas; the definitions used here
are the standard ones, on point sequences ``a (n, 3)`` and ``b (m, 3)`` with the Euclidean
point distance ``d(i, j) = |a_i - b_j|`` (mm):

- **LCSS ratio** (Vlachos et al. 2002, no time window): the length of the longest common
  subsequence, two points matching when ``d(i, j) <= eps``, divided by ``min(n, m)``.
- **Discrete Fréchet distance** (Eiter and Mannila 1994), mm: the smallest leash length
  over all monotone couplings, ``F(i, j) = max(d(i, j), min(F(i-1, j), F(i-1, j-1), F(i, j-1)))``.
- **DTW**, mm: the *sum* of point distances along the optimal warping path,
  ``C(i, j) = d(i, j) + min(C(i-1, j), C(i-1, j-1), C(i, j-1))`` (as ``similaritymeasures.dtw``
  and ``dtaidistance.dtw_ndim.distance(..., inner_dist="euclidean")``; not the square root of
  a sum of squares, which is dtaidistance's default).
- **EDR**, edit distance on real sequences (Chen et al. 2005): the least number of
  insertions, deletions and substitutions, a substitution costing 0 when ``d(i, j) <= eps``
  and 1 otherwise.

The dynamic programmes are numba kernels computing distances on the fly with two rolling
rows (O(m) memory), so long pipes at fine spacing stay cheap.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def _dist(a: np.ndarray, b: np.ndarray, i: int, j: int) -> float:
    acc = 0.0
    for k in range(a.shape[1]):
        diff = a[i, k] - b[j, k]
        acc += diff * diff
    return np.sqrt(acc)


@njit(cache=True)
def _lcss_length(a: np.ndarray, b: np.ndarray, eps: float) -> int:
    n, m = a.shape[0], b.shape[0]
    prev = np.zeros(m + 1, dtype=np.int64)
    cur = np.zeros(m + 1, dtype=np.int64)
    for i in range(1, n + 1):
        cur[0] = 0
        for j in range(1, m + 1):
            if _dist(a, b, i - 1, j - 1) <= eps:
                cur[j] = prev[j - 1] + 1
            else:
                cur[j] = max(prev[j], cur[j - 1])
        prev, cur = cur, prev
    return prev[m]


@njit(cache=True)
def _edr(a: np.ndarray, b: np.ndarray, eps: float) -> int:
    n, m = a.shape[0], b.shape[0]
    prev = np.arange(m + 1).astype(np.int64)
    cur = np.zeros(m + 1, dtype=np.int64)
    for i in range(1, n + 1):
        cur[0] = i
        for j in range(1, m + 1):
            sub = 0 if _dist(a, b, i - 1, j - 1) <= eps else 1
            cur[j] = min(prev[j - 1] + sub, prev[j] + 1, cur[j - 1] + 1)
        prev, cur = cur, prev
    return prev[m]


@njit(cache=True)
def _frechet(a: np.ndarray, b: np.ndarray) -> float:
    n, m = a.shape[0], b.shape[0]
    prev = np.empty(m)
    cur = np.empty(m)
    prev[0] = _dist(a, b, 0, 0)
    for j in range(1, m):
        prev[j] = max(prev[j - 1], _dist(a, b, 0, j))
    for i in range(1, n):
        cur[0] = max(prev[0], _dist(a, b, i, 0))
        for j in range(1, m):
            cur[j] = max(_dist(a, b, i, j), min(prev[j], prev[j - 1], cur[j - 1]))
        prev, cur = cur, prev
    return prev[m - 1]


@njit(cache=True)
def _dtw(a: np.ndarray, b: np.ndarray) -> float:
    n, m = a.shape[0], b.shape[0]
    prev = np.empty(m)
    cur = np.empty(m)
    prev[0] = _dist(a, b, 0, 0)
    for j in range(1, m):
        prev[j] = prev[j - 1] + _dist(a, b, 0, j)
    for i in range(1, n):
        cur[0] = prev[0] + _dist(a, b, i, 0)
        for j in range(1, m):
            cur[j] = _dist(a, b, i, j) + min(prev[j], prev[j - 1], cur[j - 1])
        prev, cur = cur, prev
    return prev[m - 1]


def _check(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = np.ascontiguousarray(a, dtype=np.float64)
    b = np.ascontiguousarray(b, dtype=np.float64)
    if a.ndim != 2 or b.ndim != 2 or a.shape[1] != b.shape[1]:
        raise ValueError(f"curves must be (n, d) and (m, d), got {a.shape} and {b.shape}")
    if len(a) == 0 or len(b) == 0:
        raise ValueError("curves must not be empty")
    return a, b


def lcss_ratio(a: np.ndarray, b: np.ndarray, tolerance: float) -> float:
    """LCSS length with match tolerance ``tolerance`` mm, over ``min(n, m)``; in [0, 1]."""
    a, b = _check(a, b)
    return float(_lcss_length(a, b, float(tolerance))) / min(len(a), len(b))


def edr(a: np.ndarray, b: np.ndarray, tolerance: float) -> int:
    """Edit distance on real sequences with match tolerance ``tolerance`` mm (a count)."""
    a, b = _check(a, b)
    return int(_edr(a, b, float(tolerance)))


def frechet(a: np.ndarray, b: np.ndarray) -> float:
    """Discrete Fréchet distance, mm."""
    a, b = _check(a, b)
    return float(_frechet(a, b))


def dtw(a: np.ndarray, b: np.ndarray) -> float:
    """DTW: sum of Euclidean point distances along the optimal warping path, mm."""
    a, b = _check(a, b)
    return float(_dtw(a, b))


@dataclass(frozen=True)
class Similarity:
    """One row of Table 4."""

    lcss: float  #: LCSS ratio at ``lcss_tolerance_mm``
    frechet_mm: float
    dtw_mm: float
    edr: int  #: EDR at ``edr_tolerance_mm``
    lcss_tolerance_mm: float
    edr_tolerance_mm: float
    n_points: tuple[int, int]  #: resampled points of (measured, design)

    def as_dict(self) -> dict[str, object]:
        out = asdict(self)
        out["n_points"] = list(self.n_points)
        return out


def similarity(
    measured: np.ndarray, design: np.ndarray, lcss_tolerance: float, edr_tolerance: float
) -> Similarity:
    """All four measures between two curves already resampled by arc length."""
    return Similarity(
        lcss=lcss_ratio(measured, design, lcss_tolerance),
        frechet_mm=frechet(measured, design),
        dtw_mm=dtw(measured, design),
        edr=edr(measured, design, edr_tolerance),
        lcss_tolerance_mm=float(lcss_tolerance),
        edr_tolerance_mm=float(edr_tolerance),
        n_points=(len(measured), len(design)),
    )
