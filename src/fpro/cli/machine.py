"""``fpro machine``: the free-bending die program of a path file (Section 2, Eq. 7-10)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from fpro.errors import InputError
from fpro.manufacturing.params import BendLimits, MachineParams

_M = MachineParams.model_fields
_DEFAULT_R_MIN = BendLimits.model_fields["R_min_mm"].default
_RADIUS_FORMS = ("helix", "bending")


def _positive(option: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0.0):
        raise InputError("must be a finite number > 0", field=option, value=value)


def _chatter_summary(events: tuple) -> str:
    """``none`` or the count of reversal bursts and snaps, per kind."""
    if not events:
        return "none"
    bursts = sum(e.kind == "reversals" for e in events)
    snaps = len(events) - bursts
    return f"{bursts} reversal burst(s), {snaps} snap(s) (see program.json)"


def machine(
    path_file: Annotated[Path, typer.Argument(metavar="PATH.json", help="Path file (nodes), "
                         "or a centre line (.step/.stp/.iges/.igs/.csv/.xyz) to fit first.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="Folder for program.csv/json/png.")],
    spacing: Annotated[float, typer.Option("--spacing", help="Largest sample spacing, mm.")] = 1.0,
    scene: Annotated[str | None, typer.Option(
        "--scene", help="Take the machine and bending limits from this scene's manufacturing "
        "settings (built-in name or file); the options below override them.")] = None,
    k: Annotated[float | None, typer.Option(
        "--k", help=f"Springback correction factor k of Eq. (8) [default {_M['k'].default}]."
    )] = None,
    A0: Annotated[float | None, typer.Option(
        "--A0", help=f"Distance bending die to guider A0, mm [default {_M['A0_mm'].default}]."
    )] = None,
    vz: Annotated[float | None, typer.Option(
        "--vz", help="Largest pusher feed speed v_z, mm/s (slowed where an axis limit binds) "
        f"[default {_M['v_z_mm_s'].default}].")] = None,
    radius_form: Annotated[str | None, typer.Option(
        "--radius-form",
        help="R in alpha_A = arcsin(k A0 / R): helix (R0, the paper) or bending (1/kappa).",
    )] = None,
    R_min: Annotated[float | None, typer.Option(
        "--R-min", help=f"Minimum bending radius of Eq. (11), mm [default {_DEFAULT_R_MIN}]."
    )] = None,
    springback: Annotated[
        float,
        typer.Option(
            "--springback", help="Curvature fed to the die is K x kappa (the pipe springs back)."
        ),
    ] = 1.0,
    diameter: Annotated[float, typer.Option(
        "--diameter", help="Tube diameter of a fitted centre line, mm.")] = 25.0,
    allow_violations: Annotated[
        bool,
        typer.Option(
            "--allow-violations",
            help="Write the program even where the die bound k A0 / R <= 1 fails "
            "(the die saturates at 90 deg there; program.json lists the points).",
        ),
    ] = False,
) -> None:
    """Map PATH.json to die trajectories and write DIR/program.csv, .json and .png.

    Refuses (exit 2, nothing written) where k A0 / R > 1 unless --allow-violations.
    Eq. (11) and continuity violations and die chatter (axis reversal bursts, one-sample
    snaps) are reported in program.json and on stderr; the program is then not
    manufacturable as designed.
    """
    from fpro.geometry.path import PipePath
    from fpro.manufacturing.program import build_program

    for option, value in (
        ("--spacing", spacing),
        ("--k", k),
        ("--A0", A0),
        ("--vz", vz),
        ("--R-min", R_min),
        ("--springback", springback),
    ):
        if value is not None:
            _positive(option, value)
    if radius_form is not None and radius_form not in _RADIUS_FORMS:
        raise InputError(
            f"must be one of {', '.join(_RADIUS_FORMS)}", field="--radius-form", value=radius_form
        )
    params, limits = MachineParams(), BendLimits()
    if scene is not None:
        from fpro.scene import load_scene

        loaded = load_scene(scene)
        params, limits = loaded.manufacturing.machine, loaded.manufacturing.limits
    given = {"k": k, "A0_mm": A0, "v_z_mm_s": vz, "radius_form": radius_form}
    params = params.model_copy(update={key: v for key, v in given.items() if v is not None})
    if R_min is not None:
        limits = BendLimits(**{**limits.model_dump(exclude={"kappa_range", "tau_range"}),
                               "R_min_mm": R_min})  # fmt: skip
    if path_file.suffix.lower() == ".json":
        path = PipePath.load(path_file)
    else:  # an existing design's centre line: fitted to feasible nodes (docs/export.md)
        from fpro.cad.centreline import fit_centre_line_file

        _positive("--diameter", diameter)
        fitted = fit_centre_line_file(path_file, limits, diameter=diameter)
        path = fitted.path
        typer.echo(f"{path_file}: fitted {path.length:.1f} mm with {len(path.nodes_s)} nodes, "
                   f"max distance {fitted.max_error_mm:.3f} mm, rms {fitted.rms_error_mm:.3f} mm")
    try:
        program = build_program(
            path,
            params,
            limits,
            springback=springback,
            spacing=spacing,
            allow_violations=allow_violations,
        )
    except InputError as exc:
        if exc.field == "spacing":
            raise InputError(exc.reason, field="--spacing", value=exc.value) from None
        raise exc.with_file(path_file) from None
    paths = program.write(out)  # renders everything in memory, then writes atomically
    report = program.report
    for violation in report.violations():
        typer.echo(f"warning: {path_file}: {violation}", err=True)
    t = program.t
    constant = program.trajectory.z[-1] / params.v_z_mm_s
    slowed = f" (feed slowed for the axis limits from {constant:.1f} s)" \
        if t[-1] > constant * (1.0 + 1e-9) else ""
    events = program.chatter.events if program.chatter is not None else ()
    for event in events:
        typer.echo(f"warning: {path_file}: {event}", err=True)
    verdict = "manufacturable" if program.manufacturable else "NOT manufacturable as designed"
    typer.echo(
        f"{path_file}: {t.size} samples, t = {t[0]:.3f}..{t[-1]:.3f} s{slowed}, "
        f"MVR {report.mvr_percent:.2f} %, axes X Y A B within their limits: "
        f"{'yes' if program.within_axis_limits else 'NO'}, chatter: "
        f"{_chatter_summary(events)}; {verdict}"
    )
    for file in paths.values():
        typer.echo(f"wrote {file}")
