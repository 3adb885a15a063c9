"""Bend table (LRA / YBC) of a pipe: straights and constant-radius bends, as a rotary-draw
bending shop reads it (docs/export.md).

Each bend is one row: L, the straight fed before it; R, the rotation of the tube about
its axis that turns the previous bend's plane into this one's (about the start normal
N0 for the first bend; right-handed about the tangent); A, the bend angle; and the
bend's centre-line radius CLR. A last row holds the final straight.

From a κ/τ path (Eq. 12-13, 17-18): a *bend section* is a run of node segments with
κ ≠ 0, cut at nodes where κ = 0; the straights are the rest. A section from s_a to s_b
becomes the circular arc that leaves the section's start point along T(s_a), turns by
A = ∠(T(s_a), T(s_b)) towards T(s_b) and keeps the section's length, so
CLR = (s_b − s_a) / A. A section is an ``arc`` when that arc stays within the tolerance
of the path (compared at equal arc length from the section's start pose), otherwise
``free-form``: flagged, with its error, never silently split into more bends. The whole
table is rebuilt by chaining rows from the start pose, and its largest distance to the
path at equal arc length is the stated approximation error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fpro.errors import InputError
from fpro.geometry.path import PipePath

FloatArray = NDArray[np.float64]

#: |κ| at or below this (1/mm) counts as straight.
KAPPA_EPS = 1e-9
#: A section whose arc stays within this of the path is an exact ``arc``, mm.
DEFAULT_TOLERANCE_MM = 0.01
#: Arc-length step of the error measurement and of the rebuilt centre line, mm.
CHECK_SPACING_MM = 0.5
#: Bend angles below this (radians) are no bend: the section is fed as a straight.
MIN_ANGLE_RAD = 1e-9
COLUMNS = ("bend", "L_mm", "R_deg", "A_deg", "CLR_mm", "arc_mm", "kind", "error_mm")


@dataclass(frozen=True)
class Bend:
    """One row: straight ``L`` then rotation ``R`` and bend ``A`` (radians) at radius ``clr``."""

    L: float
    R: float
    A: float
    arc: float  # arc length of the bend, mm (CLR x A)
    kind: str  # "arc" or "free-form"
    error_mm: float  # the section's own deviation from its arc

    @property
    def clr(self) -> float:
        """Centre-line radius, mm (inf for a zero angle)."""
        return self.arc / self.A if self.A > MIN_ANGLE_RAD else math.inf


@dataclass(frozen=True)
class BendTable:
    """Bends, the final straight, the start pose and the table's error against its path."""

    bends: tuple[Bend, ...]
    last_straight: float
    start: FloatArray  # (3,) mm
    frame: FloatArray  # (3, 3) rows T0, N0, B0
    error_mm: float  # largest distance of the rebuilt table to the path (nan: unknown)
    name: str | None = None

    @property
    def free_form(self) -> list[int]:
        """1-based numbers of the bends flagged free-form."""
        return [i for i, b in enumerate(self.bends, start=1) if b.kind == "free-form"]

    @property
    def length(self) -> float:
        return sum(b.L + b.arc for b in self.bends) + self.last_straight

    def points(self, s: FloatArray) -> FloatArray:
        """Centre-line points (M, 3) of the table at arc lengths ``s`` (increasing)."""
        return _chain(self, np.asarray(s, dtype=np.float64))

    def to_text(self) -> str:
        """The bend table as commented CSV text (``.lra``; degrees, mm)."""
        t0, n0, _ = self.frame
        lines = [
            f"# fpro bend table (LRA) of {self.name or 'a pipe'}: straights and "
            "constant-radius bends",
            "# L = straight before the bend (mm), R = rotation about the tube axis before the "
            "bend (deg, right-handed; the first from the start normal), A = bend angle (deg), "
            "CLR = centre-line radius (mm)",
            f"# start {_vec(self.start)} tangent {_vec(t0)} normal {_vec(n0)}",
            f"# approximation error {self.error_mm:.4g} mm (largest distance to the pipe at "
            f"equal arc length); free-form sections: "
            f"{', '.join(map(str, self.free_form)) or 'none'}",
            ",".join(COLUMNS),
        ]
        for i, b in enumerate(self.bends, start=1):
            clr = f"{b.clr:.6f}" if math.isfinite(b.clr) else ""
            lines.append(f"{i},{b.L:.6f},{math.degrees(b.R):.6f},{math.degrees(b.A):.6f},"
                         f"{clr},{b.arc:.6f},{b.kind},{b.error_mm:.4g}")  # fmt: skip
        lines.append(f"end,{self.last_straight:.6f},,,,,straight,")
        return "\n".join(lines) + "\n"


def _vec(v: FloatArray) -> str:
    return " ".join(f"{x:.6f}" for x in v)


def bend_table(path: PipePath, tolerance: float = DEFAULT_TOLERANCE_MM) -> BendTable:
    """The bend table of ``path`` (module docstring) with its measured error."""
    if not (math.isfinite(tolerance) and tolerance > 0):
        raise InputError("must be a finite number > 0", field="tolerance", value=tolerance)
    sections = _sections(path)
    frame0 = path.start_frame
    table = BendTable((), path.length, np.asarray(path.start.position), frame0, math.nan,
                      path.name)  # fmt: skip
    bends: list[Bend] = []
    fed = 0.0
    for sa, sb in sections:
        ends = path.sample_at([sa, sb])
        ta, tb = ends.tangent
        angle = float(np.arccos(np.clip(ta @ tb, -1.0, 1.0)))
        turn = _turn_direction(path, sa, sb, ta, tb)
        error = _section_error(path, sa, sb, ends.xyz[0], ta, turn, angle)
        kind = "arc" if error <= tolerance else "free-form"
        partial = BendTable(tuple(bends), 0.0, table.start, frame0, math.nan)
        pose = _end_pose(partial)
        rotation = _signed_angle(pose[2], turn, pose[1])
        bends.append(Bend(sa - fed, rotation, angle, sb - sa, kind, error))
        fed = sb
    table = BendTable(tuple(bends), path.length - fed, table.start, frame0, math.nan, path.name)
    s = np.append(np.arange(0.0, path.length, CHECK_SPACING_MM), path.length)
    error = float(np.linalg.norm(table.points(s) - path.sample_at(s).xyz, axis=1).max())
    return BendTable(table.bends, table.last_straight, table.start, frame0, error, path.name)


def _sections(path: PipePath) -> list[tuple[float, float]]:
    """(s_a, s_b) of every bend section: runs of segments with κ ≠ 0, cut at κ = 0 nodes."""
    s, k = path.nodes_s, np.abs(path.nodes_kappa)
    bent = (k[:-1] > KAPPA_EPS) | (k[1:] > KAPPA_EPS)
    out: list[tuple[float, float]] = []
    start = None
    for j, is_bent in enumerate(bent):
        if is_bent and start is None:
            start = j
        if start is not None and (not is_bent or k[j + 1] <= KAPPA_EPS):
            end = j + 1 if is_bent else j
            out.append((float(s[start]), float(s[end])))
            start = None
    if start is not None:
        out.append((float(s[start]), float(s[-1])))
    return out


def _turn_direction(path: PipePath, sa: float, sb: float, ta: FloatArray,
                    tb: FloatArray) -> FloatArray:  # fmt: skip
    """Unit vector ⊥ T(s_a) towards which the section turns (its mid normal where the end
    tangents are parallel or opposite)."""
    d = tb - (ta @ tb) * ta
    if np.linalg.norm(d) < 1e-9:
        d = path.sample_at([0.5 * (sa + sb)]).normal[0]
        d = d - (ta @ d) * ta
    return d / np.linalg.norm(d)


def _arc(p: FloatArray, t: FloatArray, d: FloatArray, angle: float, length: float,
         u: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:  # fmt: skip
    """Points at arc lengths ``u`` of the arc from ``p`` along ``t`` turning towards ``d``
    by ``angle`` over ``length``; and the tangent and turn direction at its end."""
    if angle <= MIN_ANGLE_RAD:
        return p + u[:, None] * t, t, d
    radius = length / angle
    phi = u / radius
    pts = p + radius * (np.sin(phi)[:, None] * t + (1.0 - np.cos(phi))[:, None] * d)
    c, s = math.cos(angle), math.sin(angle)
    return pts, c * t + s * d, -s * t + c * d


def _section_error(path: PipePath, sa: float, sb: float, p: FloatArray, t: FloatArray,
                   d: FloatArray, angle: float) -> float:  # fmt: skip
    """Largest distance of the section to its arc at equal arc length from s_a."""
    s = np.append(np.arange(sa, sb, CHECK_SPACING_MM), sb)
    pts, _, _ = _arc(p, t, d, angle, sb - sa, s - sa)
    return float(np.linalg.norm(pts - path.sample_at(s).xyz, axis=1).max())


def _signed_angle(a: FloatArray, b: FloatArray, axis: FloatArray) -> float:
    """Angle turning ``a`` into ``b`` about ``axis`` (all ⊥ axis), right-handed, radians."""
    return math.atan2(float(np.cross(a, b) @ axis), float(a @ b))


def _end_pose(table: BendTable) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Position, tangent and reference direction after the table's bends."""
    p, t, ref = table.start.copy(), table.frame[0].copy(), table.frame[1].copy()
    for b in table.bends:
        p = p + b.L * t
        d = math.cos(b.R) * ref + math.sin(b.R) * np.cross(t, ref)
        ends, t, ref = _arc(p, t, d, b.A, b.arc, np.array([b.arc]))
        p = ends[0]
    return p, t, ref


def _chain(table: BendTable, s: FloatArray) -> FloatArray:
    """Points of the table at arc lengths ``s``: straights and arcs chained from the start."""
    out = np.empty((len(s), 3))
    p, t, ref = table.start.copy(), table.frame[0].copy(), table.frame[1].copy()
    at = 0.0
    for b in (*table.bends, Bend(table.last_straight, 0.0, 0.0, 0.0, "straight", 0.0)):
        mask = (s >= at) & (s <= at + b.L)
        out[mask] = p + (s[mask] - at)[:, None] * t
        p, at = p + b.L * t, at + b.L
        d = math.cos(b.R) * ref + math.sin(b.R) * np.cross(t, ref)
        mask = (s > at) & (s <= at + b.arc)
        out[mask], _, _ = _arc(p, t, d, b.A, b.arc, s[mask] - at)
        ends, t, ref = _arc(p, t, d, b.A, b.arc, np.array([b.arc]))
        p, at = ends[0], at + b.arc
    out[s > at] = p + (s[s > at] - at)[:, None] * t
    return out


def parse_bend_table(text: str, *, file: str = "<text>") -> BendTable:
    """Read :meth:`BendTable.to_text` back (start pose from its header)."""
    start = frame = None
    bends: list[Bend] = []
    last = None
    for number, line in enumerate(text.splitlines(), start=1):
        if line.startswith("# start "):
            words = line.split()
            start = np.array([float(v) for v in words[2:5]])
            t0 = np.array([float(v) for v in words[6:9]])
            n0 = np.array([float(v) for v in words[10:13]])
            frame = np.array([t0, n0, np.cross(t0, n0)])
        if not line or line.startswith("#") or line.startswith(COLUMNS[0]):
            continue
        cells = line.split(",")
        try:
            if cells[0] == "end":
                last = float(cells[1])
                continue
            bends.append(Bend(float(cells[1]), math.radians(float(cells[2])),
                              math.radians(float(cells[3])), float(cells[5]), cells[6],
                              float(cells[7])))  # fmt: skip
        except (IndexError, ValueError):
            raise InputError(f"line {number}: not a bend row", file=file, value=line) from None
    if start is None or frame is None or last is None:
        raise InputError("not an fpro bend table (no start line or end row)", file=file)
    return BendTable(tuple(bends), last, start, frame, math.nan)
