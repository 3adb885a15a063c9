"""What a report shows: one :class:`PipeReport` per routed pipe, checked before anything is drawn.

Also the pieces both renderers (matplotlib PNGs, plotly HTML) share, so the two agree: the
formatting of metrics, the sampling of the κ(s), τ(s) profiles (Fig. 7-8) and of the tube
meshes, and the reading of training logs (Fig. 9). Colours are :mod:`fpro.report.palette`'s.
"""

from __future__ import annotations

import csv
import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fpro.errors import InputError
from fpro.geometry.path import PathSamples, PipePath
from fpro.manufacturing.program import MachineProgram

#: Format of numbers without a format of their own (the metrics behind the details toggle).
EXTRA_FORMAT = ".6g"
MISSING = "—"
YES, NO = "✓", "✗"

#: Columns a training log must have (Fig. 9 plots mean_return over steps) ...
PROGRESS_REQUIRED = ("steps", "mean_return")
#: ... and the ones plotted too when present (names of fpro.agents.trainer.COLUMNS).
PROGRESS_OPTIONAL = ("eval_return", "success_rate", "best_l_align")


@dataclass(frozen=True)
class CurvePanel:
    """A learning-curve panel: title, y label, log scale."""

    title: str
    label: str
    log: bool = False


#: Learning-curve panels by training-log column, in order (Fig. 9).
CURVE_PANELS: dict[str, CurvePanel] = {
    "mean_return": CurvePanel("mean return (Fig. 9a)", "return"),
    "success_rate": CurvePanel("success rate", "fraction of episodes"),
    "best_l_align": CurvePanel("best l_align (log scale)", "l_align", log=True),
}

#: κ, τ profiles are drawn from at most this many samples per pipe (plus the nodes).
MAX_PROFILE_POINTS = 600
#: Tube meshes: at most this many rings along a pipe, each of TUBE_SECTIONS vertices.
MAX_TUBE_RINGS = 160
TUBE_SECTIONS = 10
#: Sampling never finer than this (mm), whatever the pipe length.
MIN_SPACING_MM = 0.5

_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")


@dataclass(frozen=True)
class PipeReport:
    """One routed pipe: its path, die program, metrics and training log.

    ``metrics`` holds the keys that ``fpro route`` writes to ``metrics.json`` (the summary
    table reads those of :data:`fpro.report.tables.SUMMARY`); any other key is shown too.
    ``progress_csv`` is the training log of the pipe's policy (``progress.csv`` of
    ``fpro train``), or None.
    """

    name: str
    path: PipePath
    program: MachineProgram | None = None
    metrics: Mapping[str, Any] | None = None
    progress_csv: Path | str | None = None


@dataclass(frozen=True)
class PairGap:
    """Two pipes of a layout: their smallest surface gap and the gap required, mm."""

    a: str
    b: str
    gap_mm: float
    required_mm: float


@dataclass(frozen=True)
class Progress:
    """A training log: float columns (NaN where a cell is empty), ``steps`` always there."""

    file: Path
    columns: dict[str, NDArray[np.float64]]


def file_stem(name: str) -> str:
    """``name`` made safe for a file name (``die_axes_<stem>.png``)."""
    return _UNSAFE.sub("_", name).strip("_") or "pipe"


def check_pipes(pipes: Any) -> list[PipeReport]:
    """The pipes as a list, or InputError naming the first bad field (``pipes[i].name``)."""
    if isinstance(pipes, str | bytes) or not isinstance(pipes, Sequence):
        raise InputError("must be a list of PipeReport", field="pipes", value=type(pipes).__name__)
    if len(pipes) == 0:
        raise InputError("a report needs at least one pipe", field="pipes", value=[])
    stems: dict[str, str] = {}
    for i, pipe in enumerate(pipes):
        where = f"pipes[{i}]"
        if not isinstance(pipe, PipeReport):
            raise InputError("must be a PipeReport", field=where, value=type(pipe).__name__)
        if not isinstance(pipe.name, str) or not pipe.name.strip():
            raise InputError("must be a non-empty string", field=f"{where}.name", value=pipe.name)
        stem = file_stem(pipe.name)
        if stem in stems:
            raise InputError(f"same file name ({stem}) as pipe {stems[stem]!r}; names must differ",
                             field=f"{where}.name", value=pipe.name)
        stems[stem] = pipe.name
        if not isinstance(pipe.path, PipePath):
            raise InputError("must be a PipePath", field=f"{where}.path",
                             value=type(pipe.path).__name__)
        if pipe.program is not None and not isinstance(pipe.program, MachineProgram):
            raise InputError("must be a MachineProgram or None", field=f"{where}.program",
                             value=type(pipe.program).__name__)
        _check_metrics(pipe.metrics, f"{where}.metrics")
        if pipe.progress_csv is not None and not isinstance(pipe.progress_csv, str | Path):
            raise InputError("must be a file path or None", field=f"{where}.progress_csv",
                             value=pipe.progress_csv)
    return list(pipes)


def _check_metrics(metrics: Any, where: str) -> None:
    if metrics is None:
        return
    if not isinstance(metrics, Mapping):
        raise InputError("must be a dict", field=where, value=type(metrics).__name__)
    for key, value in metrics.items():
        if not isinstance(key, str):
            raise InputError("keys must be strings", field=where, value=key)
        if key in ("closed", "collision_free") and not isinstance(value, bool | np.bool_ | None):
            raise InputError("must be true or false", field=f"{where}.{key}", value=value)
        if not isinstance(value, bool | int | float | str | np.generic | None):
            try:
                json.dumps(value, allow_nan=True)
            except (TypeError, ValueError):
                raise InputError("must be a number, string, boolean or JSON value",
                                 field=f"{where}.{key}", value=type(value).__name__) from None


def format_metric(value: Any, spec: str = EXTRA_FORMAT) -> str:
    """A metric as shown in the table: ✓/✗ for booleans, MISSING for None and NaN."""
    if value is None:
        return MISSING
    if isinstance(value, bool | np.bool_):
        return YES if value else NO
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        value = float(value)
        return MISSING if math.isnan(value) else format(value, spec or EXTRA_FORMAT)
    if isinstance(value, str):
        return value
    return json.dumps(value, allow_nan=True)


def profile_samples(path: PipePath) -> PathSamples:
    """Samples of κ(s), τ(s) for plotting (Fig. 7-8): every node, at most
    MAX_PROFILE_POINTS equal steps otherwise (cached by the path)."""
    return path.sample(max(path.length / MAX_PROFILE_POINTS, MIN_SPACING_MM))


def tube_spacing(path: PipePath) -> float:
    """Ring spacing (mm) of a pipe's display tube: at most MAX_TUBE_RINGS rings."""
    return max(path.length / MAX_TUBE_RINGS, MIN_SPACING_MM)


def curve_panels(progress: Mapping[str, Progress]) -> list[str]:
    """The panels some log has data for; success rate only once some episode succeeded."""
    def has(column: str) -> bool:
        values = [log.columns[column] for log in progress.values() if column in log.columns]
        if column == "success_rate":
            return any(np.nan_to_num(v).max(initial=0.0) > 0.0 for v in values)
        return any(np.isfinite(v).any() for v in values)

    return [c for c in CURVE_PANELS if c == "mean_return" or has(c)]


def success_target() -> float:
    """ε_final, the l_align that completes a route (the environment's default;
    docs/environment.md)."""
    from fpro.env.config import RewardConfig  # imported here: the environment loads numba

    return float(RewardConfig.model_fields["eps_final"].default)


def read_progress(file: str | Path) -> Progress:
    """Read a training log (CSV with a header row; Fig. 9); InputError naming file and field."""
    file = Path(file)
    try:
        text = file.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("training log not found", file=file) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read training log: {exc}", file=file) from None
    reader = csv.reader(text.splitlines())
    header = [h.strip() for h in next(reader, [])]
    missing = [c for c in PROGRESS_REQUIRED if c not in header]
    if missing:
        raise InputError(f"training log needs the columns {', '.join(PROGRESS_REQUIRED)}",
                         file=file, field="header", value=",".join(header))
    wanted = {c: header.index(c) for c in (*PROGRESS_REQUIRED, *PROGRESS_OPTIONAL) if c in header}
    rows: dict[str, list[float]] = {c: [] for c in wanted}
    for line, row in enumerate(reader, start=2):
        if not any(cell.strip() for cell in row):
            continue
        for column, index in wanted.items():
            cell = row[index].strip() if index < len(row) else ""
            rows[column].append(_cell(cell, file, f"line {line}.{column}"))
    if not rows["steps"]:
        raise InputError("training log has no data rows", file=file)
    return Progress(file, {c: np.array(v, dtype=np.float64) for c, v in rows.items()})


def _cell(cell: str, file: Path, where: str) -> float:
    if cell == "":
        return math.nan
    try:
        return float(cell)
    except ValueError:
        raise InputError("must be a number", file=file, field=where, value=cell) from None
