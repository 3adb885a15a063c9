"""Machine program of one pipe: die trajectory, axis velocities and accelerations, export.

The program drives five axes of the free-bending machine (Section 2): ``Z`` pusher feed
(mm), ``X``/``Y`` die translation P_x/P_y (mm), ``A``/``B`` die rotation φ_A/φ_B (Eq. 9);
the die's turn about the feed axis, φ_z of Eq. (9), is carried by X, Y, A, B, not by an
axis of its own.
Inside, angles are radians; the program files use degrees. Velocities and accelerations
are the derivatives over the (non-uniform) time stamps of Eq. (10), second-order
differences inside and at the ends (``numpy.gradient`` with the time array);
their peaks are those of the paper's Fig. 10(a).

``program.csv`` has one row per sample, from the first sample's arrival at ``t_1``
(the die's move from rest to pose 1 during stage 1 is not a row of its own).
"""

from __future__ import annotations

import io
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike

from fpro.errors import InputError
from fpro.io import atomic_write_bytes, atomic_write_json, atomic_write_text
from fpro.manufacturing.axes import AXES
from fpro.manufacturing.chatter import ChatterReport, chatter
from fpro.manufacturing.constraints import (
    ContinuityLimits,
    ManufacturabilityReport,
    manufacturability,
)
from fpro.manufacturing.feed import SLACK as FEED_SLACK
from fpro.manufacturing.feed import excess, feed_schedule, times
from fpro.manufacturing.freebend import DieTrajectory, FloatArray, die_trajectory
from fpro.manufacturing.params import BendLimits, MachineParams

#: Exact column order of program.csv.
CSV_COLUMNS: tuple[str, ...] = (
    "t_s",
    "z_mm",
    "x_mm",
    "y_mm",
    "a_deg",
    "b_deg",
    "vz_mm_s",
    "vx_mm_s",
    "vy_mm_s",
    "va_deg_s",
    "vb_deg_s",
)
FILE_NAMES = {"csv": "program.csv", "json": "program.json", "png": "program.png"}
_CSV_FORMAT = "%.12g"


class Profile(Protocol):
    """Anything with sampled ``s``, ``kappa``, ``tau`` arrays (e.g. ``PathSamples``)."""

    s: ArrayLike
    kappa: ArrayLike
    tau: ArrayLike


class SampledPath(Protocol):
    """A path that samples itself (e.g. ``fpro.geometry.path.PipePath``)."""

    name: str | None
    length: float

    def sample(self, spacing: float = ...) -> Profile: ...


def axis_kinematics(t: FloatArray, q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Velocity and acceleration of an axis sampled at non-uniform times ``t``.

    Second-order differences on the uneven grid, inside and at the ends (first order when
    there are only two samples).
    """
    order = 2 if t.size >= 3 else 1
    v = np.gradient(q, t, edge_order=order)
    return v, np.gradient(v, t, edge_order=order)


@dataclass(frozen=True)
class MachineProgram:
    """The die program of one pipe, ready to export (``write``)."""

    name: str
    length_mm: float
    spacing_mm: float | None
    params: MachineParams
    limits: BendLimits
    springback: float
    allow_violations: bool
    trajectory: DieTrajectory
    report: ManufacturabilityReport
    velocity: dict[str, FloatArray]  #: axis -> (n,), mm/s or rad/s
    acceleration: dict[str, FloatArray]  #: axis -> (n,), mm/s² or rad/s²
    #: largest axis speed / limit or sqrt(acceleration / limit) (<= 1: within the limits)
    axis_limit_ratio: float = 0.0
    #: reversal bursts and snaps of the die axes (``fpro.manufacturing.chatter``)
    chatter: ChatterReport | None = None

    @property
    def within_axis_limits(self) -> bool:
        return self.axis_limit_ratio <= 1.0 + FEED_SLACK

    @property
    def chatter_free(self) -> bool:
        return self.chatter is None or self.chatter.ok

    @property
    def manufacturable(self) -> bool:
        """Eq. (11), the die bound, continuity and the axis limits all hold, and the die
        axes do not chatter."""
        return self.report.ok and self.within_axis_limits and self.chatter_free

    @property
    def t(self) -> FloatArray:
        return self.trajectory.t

    @property
    def positions(self) -> dict[str, FloatArray]:
        """Axis -> (n,) position, mm or rad."""
        return _positions(self.trajectory)

    def peaks(self) -> dict[str, dict[str, float]]:
        """Peak |velocity| and |acceleration| per axis, in file units (mm, deg)."""
        out: dict[str, dict[str, float]] = {"velocity": {}, "acceleration": {}}
        for axis, (_, unit, factor) in AXES.items():
            out["velocity"][f"{axis}_{unit}_s"] = float(
                factor * np.max(np.abs(self.velocity[axis]))
            )
            out["acceleration"][f"{axis}_{unit}_s2"] = float(
                factor * np.max(np.abs(self.acceleration[axis]))
            )
        return out

    def table(self) -> FloatArray:
        """(n, 11) array in the column order of :data:`CSV_COLUMNS` (file units)."""
        pos, vel = self.positions, self.velocity
        cols = [self.t]
        cols += [AXES[a][2] * pos[a] for a in AXES]
        cols += [AXES[a][2] * vel[a] for a in AXES]
        return np.column_stack(cols) + 0.0  # + 0.0 turns -0.0 into 0.0

    def csv_text(self) -> str:
        buf = io.StringIO()
        header = ",".join(CSV_COLUMNS)
        np.savetxt(buf, self.table(), fmt=_CSV_FORMAT, delimiter=",", header=header, comments="")
        return buf.getvalue()

    def to_json(self) -> dict[str, Any]:
        """The content of program.json."""
        p, t = self.params, self.t
        return {
            "format": "fpro-machine-program",
            "version": 1,
            "path_name": self.name,
            "path_length_mm": self.length_mm,
            "sample_count": int(t.size),
            "spacing_mm": self.spacing_mm,
            "k": p.k,
            "A0_mm": p.A0_mm,
            "v_z_mm_s": p.v_z_mm_s,
            "R_min_mm": self.limits.R_min_mm,
            "radius_form": p.radius_form,
            "springback": self.springback,
            "allow_violations": self.allow_violations,
            "t_start_s": float(t[0]),
            "t_end_s": float(t[-1]),
            "peaks": self.peaks(),
            "mvr_percent": self.report.mvr_percent,
            "manufacturable": self.manufacturable,
            "axis_limits": self.params.axes.model_dump(),
            "axis_limit_ratio": self.axis_limit_ratio,
            "constant_feed_time_s": float((self.trajectory.z[-1]) / p.v_z_mm_s),
            "violations": [v.to_json() for v in self.report.violations()],
            "chatter": None if self.chatter is None else self.chatter.to_json(),
            "columns": list(CSV_COLUMNS),
            "files": dict(FILE_NAMES),
        }

    def write(self, out_dir: str | Path) -> dict[str, Path]:
        """Write program.csv, program.json, program.png into ``out_dir`` (atomically).

        All three are rendered in memory first, so a failure leaves nothing half-written.
        """
        from fpro.manufacturing.plot import render_program_png

        out_dir = Path(out_dir)
        csv, doc, png = self.csv_text(), self.to_json(), render_program_png(self)
        paths = {key: out_dir / name for key, name in FILE_NAMES.items()}
        atomic_write_text(paths["csv"], csv)
        atomic_write_bytes(paths["png"], png)
        atomic_write_json(paths["json"], doc)
        return paths


Source = SampledPath | Profile | tuple[ArrayLike, ArrayLike, ArrayLike]


def _sampled(source: Source, spacing: float) -> tuple[list[FloatArray], str, float | None]:
    """([s, kappa, tau], path name, spacing used) of any accepted source."""
    if isinstance(source, tuple):
        arrays, name, used = list(source), "", None
    elif hasattr(source, "sample"):
        smp = source.sample(spacing=spacing)
        arrays, name, used = [smp.s, smp.kappa, smp.tau], source.name or "", spacing
    else:
        arrays, name, used = [source.s, source.kappa, source.tau], "", None
    return [np.asarray(a, dtype=np.float64) for a in arrays], name, used


def _positions(tr: DieTrajectory) -> dict[str, FloatArray]:
    return {"z": tr.z, "x": tr.P_x, "y": tr.P_y, "a": tr.phi_A, "b": tr.phi_B}


def _check_bend_direction(source: Source, limits: BendLimits) -> None:
    """Refuse a reversed bend (κ < 0) unless the limits allow bend reversal, naming the
    first negative node (or sample)."""
    if limits.bend_reversal:
        return
    nodes = getattr(source, "nodes_kappa", None)
    kappa, label = (nodes, "nodes[{}].kappa") if nodes is not None else (None, "kappa[{}]")
    if kappa is None:
        kappa = source[1] if isinstance(source, tuple) else getattr(source, "kappa", None)
    if kappa is None:
        return
    bad = np.flatnonzero(np.asarray(kappa, dtype=np.float64) < 0.0)
    if bad.size:
        raise InputError("a reversed bend (kappa < 0) needs bend_reversal: true in the "
                         "manufacturing settings", field=label.format(int(bad[0])),
                         value=float(np.asarray(kappa)[bad[0]]))  # fmt: skip


def path_chatter(source: Source, params: MachineParams, *, spacing: float = 1.0) -> ChatterReport:
    """The chatter check of ``source``'s die poses alone, without a feed schedule: chatter
    is a property of the geometry (the poses are functions of the pusher travel z), so
    this is :func:`build_program`'s verdict at a fraction of its cost. Times are those of
    the constant feed (Eq. 10); a die bound that fails saturates, as with
    ``allow_violations``."""
    (s, kappa, tau), _, _ = _sampled(source, spacing)
    traj = die_trajectory(s, kappa, tau, params, on_die_violation="clip")
    return chatter(traj.z, traj.s, traj.t, _positions(traj), params.axes.chatter,
                   transition_mm=params.k * params.A0_mm)


def build_program(
    source: Source,
    params: MachineParams,
    limits: BendLimits,
    *,
    springback: float = 1.0,
    spacing: float = 1.0,
    allow_violations: bool = False,
    continuity: ContinuityLimits | None = None,
    name: str | None = None,
) -> MachineProgram:
    """Assemble the machine program of a pipe (Eq. 7-10 plus kinematics and checks).

    ``source``: a path with ``sample(spacing)`` (``PipePath``; sampled at ``spacing`` mm),
    samples with ``s``, ``kappa``, ``tau`` (``PathSamples``), or an ``(s, kappa, tau)``
    tuple. ``params`` and ``limits`` are required: the scene's
    ``scene.manufacturing.machine`` and ``.limits``, or explicit ``MachineParams()`` and
    ``BendLimits()``. The curvature fed to the die is ``springback · κ`` (the pipe springs
    back to κ). Raises :class:`~fpro.manufacturing.freebend.DieLimitError` where the die bound
    fails, unless ``allow_violations`` (then the die saturates there and program.json
    lists the points). Eq. (11) and continuity violations never refuse; they are reported.
    """
    if not (np.isfinite(spacing) and spacing > 0.0):
        raise InputError("must be a finite number > 0", field="spacing", value=spacing)
    if not (np.isfinite(springback) and springback > 0.0):
        raise InputError("must be a finite number > 0", field="springback", value=springback)
    _check_bend_direction(source, limits)
    (s, kappa, tau), found_name, used_spacing = _sampled(source, spacing)
    policy = "clip" if allow_violations else "raise"
    traj = die_trajectory(s, springback * kappa, tau, params, on_die_violation=policy)
    report = manufacturability(
        s, kappa, tau, limits, params, springback=springback, continuity=continuity
    )
    positions = _positions(traj)
    speed = feed_schedule(traj.z, {a: positions[a] for a in ("x", "y", "a", "b")},
                          params.v_z_mm_s, params.axes)  # fmt: skip
    traj = replace(traj, t=times(traj.z, speed))  # Eq. (10) with the scheduled feed
    kin = {axis: axis_kinematics(traj.t, q) for axis, q in _positions(traj).items()}
    over = excess(traj.t, {a: positions[a] for a in ("x", "y", "a", "b")}, params.axes)
    return MachineProgram(
        name=name if name is not None else found_name,
        length_mm=float(getattr(source, "length", s[-1] - s[0])),
        spacing_mm=used_spacing,
        params=params,
        limits=limits,
        springback=float(springback),
        allow_violations=allow_violations,
        trajectory=traj,
        report=report,
        velocity={axis: v for axis, (v, _) in kin.items()},
        acceleration={axis: a for axis, (_, a) in kin.items()},
        axis_limit_ratio=float(over.max()),
        chatter=chatter(traj.z, traj.s, traj.t, _positions(traj), params.axes.chatter,
                        transition_mm=params.k * params.A0_mm),
    )
