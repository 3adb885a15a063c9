"""Shop and CAD files of pipe paths, by format (docs/export.md).

Every export is rendered in memory and checked first, then written atomically
(``fpro.io``), so a refused or failed export leaves no file behind. The file suffix must
match the format.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fpro.errors import InputError
from fpro.geometry.path import PipePath
from fpro.io import atomic_write_bytes

#: Format -> the suffixes its files may have.
SUFFIXES: dict[str, tuple[str, ...]] = {
    "step": (".step", ".stp"),
    "iges": (".iges", ".igs"),
    "xyz": (".xyz",),
    "csv": (".csv",),
    "lra": (".lra",),
    "stl": (".stl",),
}
#: Formats that hold several pipes in one file.
MULTI = ("step", "iges")
UNITS = ("mm", "m", "inch")


@dataclass(frozen=True)
class ExportOptions:
    """Settings of one export (each used by the formats named)."""

    spacing: float = 1.0  # xyz, csv, stl: sample spacing along the centre line, mm
    tolerance: float = 0.01  # step, iges: B-spline bound; lra: arc bound, mm
    unit: str = "mm"  # step: declared unit (mm, m, inch); iges: mm
    sections: int = 24  # stl: vertices around the tube


@dataclass(frozen=True)
class ExportResult:
    """What was written and the figures worth printing (one line per pipe)."""

    file: Path
    notes: tuple[str, ...]


def check_target(fmt: str, out: Path) -> None:
    """InputError unless ``fmt`` is known and ``out`` ends in one of its suffixes."""
    if fmt not in SUFFIXES:
        raise InputError(f"must be one of {', '.join(SUFFIXES)}", field="--format", value=fmt)
    if out.suffix.lower() not in SUFFIXES[fmt]:
        raise InputError(f"a {fmt} file must end in {' or '.join(SUFFIXES[fmt])}",
                         field="--out", value=str(out))  # fmt: skip


def render(paths: Sequence[PipePath], fmt: str, opts: ExportOptions) -> tuple[bytes, list[str]]:
    """The file's bytes and a note per pipe (InputError for bad settings)."""
    if not paths:
        raise InputError("no path to export", field="PATH")
    if len(paths) > 1 and fmt not in MULTI:
        raise InputError(f"holds one pipe; only {' and '.join(MULTI)} take several",
                         field="--format", value=fmt)  # fmt: skip
    for option, value in (("--spacing", opts.spacing), ("--tolerance", opts.tolerance)):
        if not (np.isfinite(value) and value > 0):
            raise InputError("must be a finite number > 0", field=option, value=value)
    if opts.unit not in UNITS:
        raise InputError(f"must be one of {', '.join(UNITS)}", field="--unit", value=opts.unit)
    if fmt == "iges" and opts.unit != "mm":
        raise InputError("iges files are written in mm (step takes m and inch)",
                         field="--unit", value=opts.unit)  # fmt: skip
    path = paths[0]
    if fmt in MULTI:
        return _cad(paths, fmt, opts)
    if fmt == "xyz":
        xyz = path.resample(opts.spacing).xyz
        text = "".join(f"{x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in xyz.tolist())
        return text.encode(), [f"{len(xyz)} points {opts.spacing:g} mm apart"]
    if fmt == "csv":
        return path.csv_text(opts.spacing).encode(), [f"centre line at <= {opts.spacing:g} mm"]
    if fmt == "stl":
        return path.mesh_bytes("stl", opts.spacing, opts.sections), ["tube mesh"]
    from fpro.cad.lra import bend_table

    table = bend_table(path, opts.tolerance)
    flagged = ", ".join(map(str, table.free_form)) or "none"
    note = (f"{len(table.bends)} bends, approximation error {table.error_mm:.4g} mm; "
            f"free-form (not exact arcs within {opts.tolerance:g} mm): {flagged}")  # fmt: skip
    return table.to_text().encode(), [note]


def _cad(paths: Sequence[PipePath], fmt: str, opts: ExportOptions) -> tuple[bytes, list[str]]:
    from fpro.cad import occ
    from fpro.cad.curve import centre_line_curve

    occ.require()
    shapes, notes = [], []
    for i, path in enumerate(paths, start=1):
        name = path.name or f"pipe-{i}"
        fitted = centre_line_curve(path, opts.tolerance)
        shapes.append((f"{name} centre line", occ.edge(fitted.curve)))
        notes.append(f"{name}: B-spline degree {fitted.degree}, {fitted.poles} poles, "
                     f"{fitted.error_mm:.2g} mm from the κ/τ centre line")  # fmt: skip
    return occ.write_named(shapes, fmt, opts.unit), notes


def export(paths: Sequence[PipePath], fmt: str, out: Path,
           opts: ExportOptions | None = None) -> ExportResult:  # fmt: skip
    """Check, render, then write ``paths`` as ``fmt`` to ``out`` atomically."""
    check_target(fmt, out)
    data, notes = render(paths, fmt, opts or ExportOptions())
    atomic_write_bytes(out, data)
    return ExportResult(out, tuple(notes))
