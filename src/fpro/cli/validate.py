"""``fpro validate``: compare a scanned pipe with its design (Section 4.4, Table 4, Fig. 12)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from fpro.errors import InputError
from fpro.validate.pipeline import Checks, ValidationConfig

_C = Checks.model_fields
_V = ValidationConfig.model_fields
#: CLI parameter -> (section of ValidationConfig or "", config field, option)
_FIELDS = {
    "spacing": ("", "spacing_mm", "--spacing"),
    "tolerance": ("", "lcss_tolerance_mm", "--tolerance"),
    "edr_tolerance": ("", "edr_tolerance_mm", "--edr-tolerance"),
    "trim_start": ("", "trim_start_mm", "--trim-start"),
    "trim_end": ("", "trim_end_mm", "--trim-end"),
    "previous_springback": ("", "previous_springback", "--previous-springback"),
    "check_on": ("checks", "apply_to", "--check-on"),
    "min_lcss": ("checks", "min_lcss", "--min-lcss"),
    "max_frechet": ("checks", "max_frechet_mm", "--max-frechet"),
    "max_dtw": ("checks", "max_dtw_mm", "--max-dtw"),
    "max_edr": ("checks", "max_edr", "--max-edr"),
    "max_deviation": ("checks", "max_deviation_mm", "--max-deviation"),
    "tolerance_mm": ("checks", "max_deviation_mm", "--tolerance-mm"),
    "acceptance": ("checks", "acceptance", "--acceptance"),
    "max_radius_error": ("checks", "max_radius_error", "--max-radius-error"),
    "min_coverage": ("checks", "min_coverage", "--min-coverage"),
}
_OPTIONS = {field: option for _, field, option in _FIELDS.values()}


def _trim(option: str, value: str) -> float | None:
    """``auto`` or a length in mm."""
    if value.strip().lower() == "auto":
        return None
    try:
        return float(value)
    except ValueError:
        raise InputError("must be a length in mm or 'auto'", field=option, value=value) from None


def validate(
    ctx: typer.Context,
    design: Annotated[Path, typer.Option("--design", help="Design path file (JSON).")],
    scan: Annotated[Path, typer.Option("--scan", help="Scan: .ply, .xyz, .csv or .stl (mm).")],
    out: Annotated[Path, typer.Option("--out", help="Folder for metrics.json and figures.")],
    tolerance: Annotated[
        float | None,
        typer.Option("--tolerance", help="LCSS tolerance, mm (default: the pipe diameter)."),
    ] = None,
    edr_tolerance: Annotated[
        float | None,
        typer.Option("--edr-tolerance", help="EDR tolerance, mm (default: --tolerance)."),
    ] = None,
    spacing: Annotated[
        float, typer.Option("--spacing", help="Arc-length resampling of both axes, mm.")
    ] = _V["spacing_mm"].default,
    trim_start: Annotated[
        str, typer.Option("--trim-start", help="Transition cut at the start, mm, or auto.")
    ] = "auto",
    trim_end: Annotated[
        str, typer.Option("--trim-end", help="Transition cut at the end, mm, or auto.")
    ] = "auto",
    check_on: Annotated[
        str, typer.Option("--check-on", help="Check the core or the complete pipe.")
    ] = _C["apply_to"].default,
    min_lcss: Annotated[float, typer.Option("--min-lcss", help="Least LCSS ratio.")] = _C[
        "min_lcss"
    ].default,
    max_frechet: Annotated[
        float | None,
        typer.Option("--max-frechet", help="Largest Fréchet distance, mm (default: diameter)."),
    ] = None,
    max_dtw: Annotated[float | None, typer.Option("--max-dtw", help="Largest DTW, mm.")] = None,
    max_edr: Annotated[int | None, typer.Option("--max-edr", help="Largest EDR count.")] = None,
    tolerance_mm: Annotated[float | None, typer.Option(
        "--tolerance-mm", help="Tolerance: largest deviation of the core axis from the design "
        f"after registration, mm [default {_C['max_deviation_mm'].default:g}].")] = None,
    acceptance: Annotated[str, typer.Option(
        "--acceptance", help="shop: --tolerance-mm and Table 4's measures; paper: Table 4's "
        "LCSS and FD only.")] = _C["acceptance"].default,
    max_deviation: Annotated[
        float | None, typer.Option("--max-deviation", help="Same as --tolerance-mm.")
    ] = None,
    max_radius_error: Annotated[
        float, typer.Option("--max-radius-error", help="Largest relative tube radius error.")
    ] = _C["max_radius_error"].default,
    min_coverage: Annotated[
        float, typer.Option("--min-coverage", help="Least share of the design the core covers.")
    ] = _C["min_coverage"].default,
    previous_springback: Annotated[
        float,
        typer.Option("--previous-springback", help="--springback K the pipe was made with."),
    ] = _V["previous_springback"].default,
    config: Annotated[
        Path | None,
        typer.Option(
            "--config",
            help="YAML file of validation settings (ValidationConfig, with its checks, axis "
            "and registration sections); options given here override it.",
        ),
    ] = None,
) -> None:
    """Compare a scanned pipe with its design: Table 4, deviation figure, springback.

    Extracts the scan's axis, registers it to DESIGN and writes DIR/metrics.json, axis.csv,
    deviation.png and deviation.html; prints Table 4 and the springback-corrected
    ``fpro machine`` command.

    Exit 0 when every check passes, 1 when a measured check fails, 2 on bad input (then
    nothing is written).
    """
    from fpro.cli.options import build, explicit
    from fpro.geometry.path import PipePath
    from fpro.io import read_mapping
    from fpro.validate.cloud import load_cloud
    from fpro.validate.pipeline import validate_scan
    from fpro.validate.report import summary_text, write_results

    given = explicit(ctx)
    if {"tolerance_mm", "max_deviation"} <= given:
        raise InputError("give one of --tolerance-mm and --max-deviation (the same check)",
                         field="--max-deviation", value=max_deviation)  # fmt: skip
    values = read_mapping(config) if config is not None else {}
    sections = {"": values}
    if isinstance(values.get("checks", {}), dict):
        sections["checks"] = values["checks"] = dict(values.get("checks", {}))
    from_cli = set()
    for param, (section, field, option) in _FIELDS.items():
        if param in given and section in sections:
            value = ctx.params[param]
            sections[section][field] = _trim(option, value) if param.startswith("trim") else value
            from_cli.add(field)
    cfg = build(ValidationConfig, _OPTIONS, values, None if config is None else from_cli, config)
    path = PipePath.load(design)
    cloud = load_cloud(scan)
    result = validate_scan(path, cloud.points, cfg, scan_name=str(scan))
    written = write_results(result, out, design, scan)
    if cloud.dropped:
        typer.echo(f"warning: {scan}: {cloud.dropped} non-finite points dropped", err=True)
    typer.echo(summary_text(result, design, out))
    typer.echo("wrote " + ", ".join(str(p) for p in written))
    if not result.passed:
        raise typer.Exit(code=1)
