"""An existing design's centre line (STEP, IGES, CSV or XYZ) as points, then as κ/τ nodes.

CAD files: every edge outside a surface or solid (a tube beside its centre line is
skipped) is sampled ``POINT_SPACING_MM`` apart and the edges are chained
end to end into one polyline (a wire of lines and arcs, or one B-spline); the chain
must be connected within ``JOIN_TOLERANCE_MM`` and runs the way the file's first edge
runs. Text files are read by ``fpro.io.read_points_text``. The points then go through
the centre-line fitter (``fpro.geometry.fit``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from fpro.errors import InputError
from fpro.geometry.fit import FitResult, fit_centreline
from fpro.io import read_points_text
from fpro.manufacturing.params import BendLimits

FloatArray = NDArray[np.float64]

#: Sample spacing along CAD edges, mm.
POINT_SPACING_MM = 1.0
#: Largest gap between two edges that still counts as one centre line, mm.
JOIN_TOLERANCE_MM = 0.01
#: Suffixes read as text points.
TEXT_SUFFIXES = (".csv", ".xyz", ".txt")


def read_centre_line(file: Path) -> FloatArray:
    """(M, 3) points of the centre line in ``file``, mm (InputError naming the file)."""
    from fpro.cad.occ import cad_format

    suffix = file.suffix.lower()
    if not file.is_file():
        raise InputError("file not found", file=file)
    if cad_format(file) is not None:
        return _cad_points(file)
    if suffix in TEXT_SUFFIXES:
        return read_points_text(file)
    raise InputError("a centre line is a .step/.stp/.iges/.igs/.csv/.xyz file", file=file)


def _cad_points(file: Path) -> FloatArray:
    from fpro.cad import occ

    curves = [shape for _, shape in occ.read_named_shapes(file) if not occ.has_faces(shape)]
    chains = [pts for shape in curves for pts in occ.curve_points(shape, POINT_SPACING_MM)]
    if not chains:
        raise InputError("holds no curve (edge) to read a centre line from", file=file)
    return chain(chains, file=file)


def chain(pieces: list[FloatArray], *, file: Path | str) -> FloatArray:
    """Join polylines that meet end to end (either way round) into one, grown at both
    ends from the first piece, so the line runs the way the file's first edge runs."""
    todo = list(pieces)
    line = todo.pop(0)

    def meets(p: FloatArray, q: FloatArray) -> bool:
        return bool(np.linalg.norm(p - q) <= JOIN_TOLERANCE_MM)

    while todo:
        for i, p in enumerate(todo):
            if meets(line[-1], p[0]) or meets(line[-1], p[-1]):
                piece = todo.pop(i)
                line = np.vstack([line, (piece if meets(line[-1], piece[0]) else piece[::-1])[1:]])
                break
            if meets(line[0], p[-1]) or meets(line[0], p[0]):
                piece = todo.pop(i)
                line = np.vstack([(piece if meets(line[0], piece[-1]) else piece[::-1])[:-1], line])
                break
        else:
            raise InputError(f"its {len(pieces)} edges do not form one connected centre line "
                             f"(gap > {JOIN_TOLERANCE_MM} mm)", file=file)  # fmt: skip
    return line


def fit_centre_line_file(file: Path, limits: BendLimits, *, diameter: float,
                         node_spacing_mm: float = 20.0) -> FitResult:  # fmt: skip
    """Read ``file`` and fit feasible κ/τ nodes to it (start and end tangents from its
    first and last legs); the result states its distance to the input."""
    points = read_centre_line(file)
    try:
        return fit_centreline(points, r_min_mm=limits.R_min_mm,
                              kappa_range=limits.signed_kappa_range, tau_range=limits.tau_range,
                              torsion_ratio=limits.torsion_ratio_max,
                              diameter=diameter, node_spacing_mm=node_spacing_mm,
                              name=file.stem)  # fmt: skip
    except InputError as exc:
        raise exc.with_file(file) from None
