"""``fpro scan simulate``: a simulated laser scan of the pipe made from a design."""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Annotated

import typer

from fpro.errors import InputError
from fpro.validate.scan import ScanSimConfig

app = typer.Typer(help="Simulated scans of manufactured pipes.", no_args_is_help=True)

_F = ScanSimConfig.model_fields
#: config field -> CLI option
_OPTIONS = {
    "kappa_factor": "--kappa-factor", "tau_factor": "--tau-factor", "lead_in_mm": "--lead-in",
    "lead_out_mm": "--lead-out", "n_points": "--points", "noise_mm": "--noise",
    "density_contrast": "--density-contrast", "occlusion_fraction": "--occlusion",
    "patch_length_mm": "--patch-length", "patch_angle_deg": "--patch-angle",
    "outlier_fraction": "--outliers", "outlier_margin_mm": "--outlier-margin",
    "transform": "--transform", "translation_mm": "--translation",
    "axis_spacing_mm": "--axis-spacing", "seed": "--seed",
}  # fmt: skip
#: CLI parameter -> config field
_PARAMS = {
    "seed": "seed", "kappa_factor": "kappa_factor", "tau_factor": "tau_factor",
    "lead_in": "lead_in_mm", "lead_out": "lead_out_mm", "points": "n_points",
    "noise": "noise_mm", "density_contrast": "density_contrast",
    "occlusion": "occlusion_fraction", "patch_length": "patch_length_mm",
    "patch_angle": "patch_angle_deg", "outliers": "outlier_fraction",
    "outlier_margin": "outlier_margin_mm", "transform": "transform",
    "translation": "translation_mm", "axis_spacing": "axis_spacing_mm",
}  # fmt: skip
_CLOUD_SUFFIXES = (".ply", ".xyz", ".csv")


def _opt(field: str) -> typer.models.OptionInfo:
    return typer.Option(_OPTIONS[field], help=f"{_F[field].description or field}.")


@app.command("simulate")
def simulate(
    ctx: typer.Context,
    design: Annotated[Path, typer.Option("--design", help="Design path file (JSON).")],
    out: Annotated[Path, typer.Option("--out", help="Cloud to write: .ply, .xyz or .csv.")],
    seed: Annotated[int, _opt("seed")] = _F["seed"].default,
    kappa_factor: Annotated[float, _opt("kappa_factor")] = _F["kappa_factor"].default,
    tau_factor: Annotated[float, _opt("tau_factor")] = _F["tau_factor"].default,
    lead_in: Annotated[float, _opt("lead_in_mm")] = _F["lead_in_mm"].default,
    lead_out: Annotated[float, _opt("lead_out_mm")] = _F["lead_out_mm"].default,
    points: Annotated[int, _opt("n_points")] = _F["n_points"].default,
    noise: Annotated[float, _opt("noise_mm")] = _F["noise_mm"].default,
    density_contrast: Annotated[float, _opt("density_contrast")] = _F["density_contrast"].default,
    occlusion: Annotated[float, _opt("occlusion_fraction")] = _F["occlusion_fraction"].default,
    patch_length: Annotated[float, _opt("patch_length_mm")] = _F["patch_length_mm"].default,
    patch_angle: Annotated[float, _opt("patch_angle_deg")] = _F["patch_angle_deg"].default,
    outliers: Annotated[float, _opt("outlier_fraction")] = _F["outlier_fraction"].default,
    outlier_margin: Annotated[float, _opt("outlier_margin_mm")] = _F["outlier_margin_mm"].default,
    transform: Annotated[
        bool, typer.Option("--transform/--no-transform", help="Random scanner frame.")
    ] = _F["transform"].default,
    translation: Annotated[float, _opt("translation_mm")] = _F["translation_mm"].default,
    axis_spacing: Annotated[float, _opt("axis_spacing_mm")] = _F["axis_spacing_mm"].default,
    config: Annotated[
        Path | None,
        typer.Option(
            "--config", help="YAML file of ScanSimConfig fields; options given here override it."
        ),
    ] = None,
) -> None:
    """Write a simulated scan OUT of the pipe bent from DESIGN, with its ground truth beside
    it: OUT's stem + .axis.csv (true axis with transitions, scanner frame) and + .truth.json
    (design -> scanner transform, springback factors, radius, transitions)."""
    import numpy as np

    from fpro.cli.options import build, explicit
    from fpro.geometry.path import PipePath
    from fpro.io import atomic_write_bytes, atomic_write_text, read_mapping
    from fpro.validate.cloud import cloud_bytes
    from fpro.validate.scan import simulate_design, truth_paths

    if out.suffix.lower() not in _CLOUD_SUFFIXES:
        raise InputError(
            f"unsupported cloud format: use one of {', '.join(_CLOUD_SUFFIXES)}",
            field="--out", value=str(out),
        )  # fmt: skip
    values = read_mapping(config) if config is not None else {}
    given = explicit(ctx) & _PARAMS.keys()
    values.update({_PARAMS[p]: ctx.params[p] for p in given})
    from_cli = None if config is None else {_PARAMS[p] for p in given}
    cfg = build(ScanSimConfig, _OPTIONS, values, from_cli, config)
    path = PipePath.load(design)
    sim = simulate_design(path, cfg)
    axis_file, truth_file = truth_paths(out)
    cloud = cloud_bytes(sim.points, out.suffix)
    buf = io.StringIO()
    np.savetxt(buf, np.column_stack([sim.axis_s, sim.axis_xyz]), fmt="%.6f", delimiter=",",
               header="s_mm,x_mm,y_mm,z_mm", comments="")  # fmt: skip
    truth = {
        "design": str(design),
        "scan": str(out),
        "transform_design_to_scan": sim.transform.tolist(),
        "radius_mm": sim.radius,
        "lead_in_mm": sim.lead_in_mm,
        "lead_out_mm": sim.lead_out_mm,
        "points": len(sim.points),
        "config": json.loads(cfg.model_dump_json()),
    }
    atomic_write_bytes(out, cloud)
    atomic_write_text(axis_file, buf.getvalue())
    atomic_write_text(truth_file, json.dumps(truth, indent=2) + "\n")
    typer.echo(
        f"{out}: {len(sim.points)} points of a {2 * sim.radius:g} mm tube, axis "
        f"{sim.axis_s[-1]:.1f} mm (curvature x{cfg.kappa_factor:g}, torsion x{cfg.tau_factor:g})"
    )
    typer.echo(f"wrote {out}, {axis_file}, {truth_file}")
