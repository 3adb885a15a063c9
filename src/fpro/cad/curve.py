"""A pipe's centre line as a B-spline curve, and the distance between two curves.

The κ/τ reconstruction (Eq. 12-13, 17-18; docs/path-format.md) is sampled every
``FIT_SPACING_MM`` of arc length and approximated by a C2 B-spline parametrised by arc
length (``fpro.cad.occ.bspline``). The result is then measured, never assumed: both
curves are sampled densely and the largest distance from either to the other (a
Hausdorff distance, point to polyline) is the reported error; while it exceeds the
tolerance the fit is redone on samples half as far apart.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from fpro.cad import occ
from fpro.errors import FproError
from fpro.geometry.path import PipePath

FloatArray = NDArray[np.float64]

#: Spacing of the reconstruction samples the B-spline is fitted to, mm.
FIT_SPACING_MM = 2.0
#: Tolerance handed to the approximation at the fitting points, mm.
FIT_TOLERANCE_MM = 1e-4
#: Spacing of the dense samples the error is measured on, mm (polyline chord error
#: kappa h^2 / 8 = 3e-6 mm at kappa = 0.01 / mm).
MEASURE_SPACING_MM = 0.05
#: Default bound on the measured distance, mm.
DEFAULT_TOLERANCE_MM = 0.01
#: Halvings of the fitting spacing tried before giving up.
MAX_REFINEMENTS = 4


@dataclass(frozen=True)
class CentreLineCurve:
    """A B-spline (OCC ``Geom_BSplineCurve``) and its measured distance to the path."""

    curve: Any
    error_mm: float
    poles: int
    degree: int


def polyline_distance(points: FloatArray, polyline: FloatArray) -> FloatArray:
    """Distance (M,) of each point to a dense polyline (L, 3): the nearer of the two
    segments at the nearest vertex (exact where the polyline is dense against its
    curvature, as every curve measured here is)."""
    nearest = cKDTree(polyline).query(points)[1]
    best = np.full(len(points), np.inf)
    for first in (nearest - 1, nearest):
        i = np.clip(first, 0, len(polyline) - 2)
        a, ab = polyline[i], polyline[i + 1] - polyline[i]
        t = np.clip(np.einsum("ij,ij->i", points - a, ab) / np.einsum("ij,ij->i", ab, ab), 0, 1)
        best = np.minimum(best, np.linalg.norm(points - (a + t[:, None] * ab), axis=1))
    return best


def curve_distance(a: FloatArray, b: FloatArray) -> float:
    """Symmetric (Hausdorff) distance between two densely sampled curves, mm."""
    return float(max(polyline_distance(a, b).max(), polyline_distance(b, a).max()))


def sample_curve(curve: Any, spacing: float = MEASURE_SPACING_MM) -> FloatArray:
    """Points of a Geom curve at equal parameter steps (its parameter is arc length here)."""
    a, b = curve.FirstParameter(), curve.LastParameter()
    n = max(2, int(np.ceil((b - a) / spacing)) + 1)
    return occ.evaluate(curve, np.linspace(a, b, n))


def centre_line_curve(path: PipePath, tolerance: float = DEFAULT_TOLERANCE_MM) -> CentreLineCurve:
    """The path's centre line as a B-spline within ``tolerance`` mm of the κ/τ
    reconstruction, as measured (module docstring); FproError when no fit gets there."""
    reference = path.resample(MEASURE_SPACING_MM).xyz
    spacing = FIT_SPACING_MM
    error = np.inf
    for _ in range(MAX_REFINEMENTS + 1):
        samples = path.resample(min(spacing, path.length / 2))
        curve = occ.bspline(samples.s, samples.xyz, min(FIT_TOLERANCE_MM, tolerance / 10))
        error = curve_distance(sample_curve(curve), reference)
        if error <= tolerance:
            return CentreLineCurve(curve, error, curve.NbPoles(), curve.Degree())
        spacing /= 2
    raise FproError(f"the B-spline stays {error:.3g} mm from the centre line, above the "
                    f"tolerance {tolerance:g} mm")  # fmt: skip
