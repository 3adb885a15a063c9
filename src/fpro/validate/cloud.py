"""Reading and writing scan point clouds (.ply, .xyz, .csv, .stl), in millimetres.

- ``.ply``: the vertices (point cloud or mesh), via trimesh.
- ``.stl``: a scanner mesh; its vertices, topped up with area-weighted surface samples when
  the mesh is coarse (fewer than ``STL_MIN_POINTS`` vertices).
- ``.xyz``: whitespace-separated text, the first three columns are x, y, z.
- ``.csv``: comma-separated text, the first three columns are x, y, z; one header line is
  allowed.

Rows with non-finite coordinates are dropped (and counted); a cloud with no finite point is
an error.
"""

from __future__ import annotations

import io
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from fpro.errors import InputError
from fpro.io import atomic_write_bytes

SUFFIXES = (".ply", ".xyz", ".csv", ".stl")
#: A coarser STL mesh is densified by surface sampling up to this many points.
STL_MIN_POINTS = 50_000
#: Fewer points than this cannot describe a tube.
MIN_POINTS = 100


@dataclass(frozen=True)
class Cloud:
    """Points read from a scan file."""

    points: np.ndarray  #: (n, 3) float64, finite
    dropped: int  #: rows dropped for non-finite coordinates


def _read_text(path: Path, delimiter: str | None) -> np.ndarray:
    """x, y, z from the first three columns; ``#`` comments; a CSV may have a header."""
    skip = 0
    if delimiter == ",":
        with path.open(encoding="utf-8") as handle:
            for line in handle:
                if line.strip() and not line.lstrip().startswith("#"):
                    try:
                        float(line.split(",")[0])
                    except ValueError:
                        skip = 1  # a header line (comment lines before it are not counted)
                    break
    try:
        with path.open(encoding="utf-8") as handle:
            lines = (ln for ln in handle if ln.strip() and not ln.lstrip().startswith("#"))
            if skip:
                next(lines, None)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)  # "no data": reported below
                rows = np.loadtxt(lines, delimiter=delimiter, usecols=(0, 1, 2), ndmin=2)
    except ValueError as exc:
        raise InputError(f"not a table of x, y, z numbers: {exc}", file=path) from None
    return np.asarray(rows, dtype=np.float64)


def _read_trimesh(path: Path, file_type: str) -> np.ndarray:
    loaded = trimesh.load(path, file_type=file_type, force=None, process=False)
    if isinstance(loaded, trimesh.Scene):
        geoms = list(loaded.geometry.values())
        loaded = trimesh.util.concatenate(geoms) if geoms else trimesh.PointCloud(np.empty((0, 3)))
    points = np.asarray(loaded.vertices, dtype=np.float64)
    if file_type == "stl" and isinstance(loaded, trimesh.Trimesh) and len(points):
        if len(points) < STL_MIN_POINTS and loaded.area > 0:
            extra, _ = trimesh.sample.sample_surface(loaded, STL_MIN_POINTS - len(points), seed=0)
            points = np.concatenate([points, extra])
    return points


def load_cloud(path: str | Path) -> Cloud:
    """Read a scan; any unreadable, unsupported or empty file is an :class:`InputError`."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise InputError(
            f"unsupported scan format {suffix or '(none)'!r}: use one of {', '.join(SUFFIXES)}",
            file=path,
        )
    if not path.is_file():
        raise InputError("file not found", file=path)
    try:
        if suffix == ".xyz":
            points = _read_text(path, None)
        elif suffix == ".csv":
            points = _read_text(path, ",")
        else:
            points = _read_trimesh(path, suffix[1:])
    except InputError:
        raise
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read: {exc}", file=path) from None
    except Exception as exc:  # trimesh raises many types on corrupt files
        raise InputError(f"corrupt {suffix[1:].upper()} file: {exc}", file=path) from None
    points = points.reshape(-1, 3) if points.size else np.empty((0, 3))
    finite = np.all(np.isfinite(points), axis=1)
    points = np.ascontiguousarray(points[finite])
    if len(points) < MIN_POINTS:
        raise InputError(
            f"the cloud has {len(points)} finite points; a tube scan needs at least {MIN_POINTS}",
            file=path,
        )
    return Cloud(points=points, dropped=int((~finite).sum()))


def cloud_bytes(points: np.ndarray, suffix: str) -> bytes:
    """Encode points for a file with ``suffix`` (.ply binary via trimesh, .xyz or .csv)."""
    suffix = suffix.lower()
    if suffix == ".ply":
        return trimesh.PointCloud(points).export(file_type="ply")
    if suffix in (".xyz", ".csv"):
        buf = io.StringIO()
        delimiter = " " if suffix == ".xyz" else ","
        header = "" if suffix == ".xyz" else "x,y,z"
        np.savetxt(buf, points, fmt="%.6f", delimiter=delimiter, header=header, comments="")
        return buf.getvalue().encode("utf-8")
    raise InputError(f"unsupported cloud format {suffix!r}: use .ply, .xyz or .csv", field="out")


def write_cloud(path: str | Path, points: np.ndarray) -> None:
    """Write a cloud atomically, the format chosen by the suffix."""
    atomic_write_bytes(path, cloud_bytes(points, Path(path).suffix))
