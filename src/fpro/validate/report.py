"""Validation outputs: Table 4 text, ``metrics.json``, ``axis.csv``, ``deviation.png``
(Fig. 12: the measured axis coloured by its local deviation from the design) and
``deviation.html`` (one self-contained plotly file).

:func:`write_results` renders every output in memory first and then writes each file
atomically, so an error while rendering leaves the folder untouched.
"""

from __future__ import annotations

import io
import json
import shlex
from pathlib import Path

import numpy as np

from fpro.io import atomic_write_bytes, atomic_write_text
from fpro.validate.pipeline import ValidationResult

#: Colour map from blue (small deviation) to red (large), as Fig. 12.
_CMAP = "jet"
#: A curvature scale this far from 1 is named as the likely cause of a failed check.
_SPRINGBACK_NOTE = 0.005
FILES = ("metrics.json", "axis.csv", "deviation.png", "deviation.html")

DEFINITIONS = {
    "deviation": "minimum Euclidean distance of a measured axis point to the design curve, mm",
    "LCSS": "longest common subsequence (points match within lcss_tolerance_mm) / min(n, m)",
    "FD": "discrete Fréchet distance (Eiter & Mannila), mm",
    "DTW": "sum of Euclidean point distances along the optimal warping path, mm",
    "ED": "edit distance on real sequences (EDR, Chen et al.): insertions, deletions and "
    "substitutions, a pair within edr_tolerance_mm costing 0",
    "resampling": "both axes resampled by arc length, equal steps of at most spacing_mm",
    "springback": "kappa_scale = manufactured / designed curvature (least-squares fit of the "
    "scaled design to the measured core); K = K_previous / kappa_scale",
}


def machine_command(design_file: str | Path, out_dir: str | Path, K: float) -> str:
    """The ``fpro machine`` call that writes the springback-corrected program."""
    target = Path(out_dir) / "machine-corrected"
    return (
        f"fpro machine {shlex.quote(str(design_file))} --out {shlex.quote(str(target))} "
        f"--springback {K:.4f}"
    )


def table4(result: ValidationResult) -> str:
    """The similarity table laid out like the paper's Table 4."""
    rows = [
        ("Complete pipe (with transitions)", result.complete.similarity),
        ("Core pipe (transitions removed)", result.core.similarity),
    ]
    head = f"{'Pipe version':<34} {'LCSS':>6} {'FD (mm)':>9} {'DTW (mm)':>10} {'ED':>5}"
    lines = [head, "-" * len(head)]
    for name, sim in rows:
        lines.append(
            f"{name:<34} {sim.lcss:>6.2f} {sim.frechet_mm:>9.2f} {sim.dtw_mm:>10.2f} {sim.edr:>5d}"
        )
    sim = result.complete.similarity
    lines.append(
        f"LCSS tolerance {sim.lcss_tolerance_mm:g} mm, ED tolerance {sim.edr_tolerance_mm:g} mm, "
        f"resampled every {result.config.spacing_mm:g} mm or less"
    )
    return "\n".join(lines)


def summary_text(result: ValidationResult, design_file: str | Path, out_dir: str | Path) -> str:
    """Table 4, radius, springback and the checks, as printed by ``fpro validate``."""
    ax = result.axis
    lines = [
        table4(result),
        "",
        f"tube radius {ax.radius:.3f} mm (design {result.design_radius_mm:g} mm, "
        f"spread {ax.radius_mad:.3f} mm); registration RMS {result.registration.rms_mm:.2f} mm",
        f"trimmed transitions: start {result.trim['start_mm']:.1f} mm "
        f"({result.trim['mode_start']}), end {result.trim['end_mm']:.1f} mm "
        f"({result.trim['mode_end']}); automatic trims capped at "
        f"{result.trim['auto_cap_mm']:.0f} mm (2 k A0)",
    ]
    sb = result.springback
    if sb.K is None:
        lines.append("springback: not measurable (the core is nearly straight)")
    else:
        lines.append(
            f"springback: curvature x{sb.kappa_scale:.4f} of the design "
            f"(fit RMS {sb.rms_fit_mm:.2f} mm); next pipe: "
            f"{machine_command(design_file, out_dir, sb.K)}"
        )
    for c in result.checks:
        lines.append(
            f"{'PASS' if c.passed else 'FAIL'}  {c.name}: {c.value:.4g} {c.relation} {c.limit:.4g}"
        )
    lines.append(f"result: {'PASS' if result.passed else 'FAIL'}")
    if not result.passed and sb.K is not None and abs(sb.kappa_scale - 1.0) > _SPRINGBACK_NOTE:
        lines.append(f"the pipe springs back to x{sb.kappa_scale:.4f} of the design curvature; "
                     f"make the next one with: {machine_command(design_file, out_dir, sb.K)}")
    return "\n".join(lines)


def metrics(
    result: ValidationResult, design_file: str | Path, scan_file: str | Path, out_dir: str | Path
) -> dict[str, object]:
    """The ``metrics.json`` document."""
    ax, reg, sb = result.axis, result.registration, result.springback
    springback: dict[str, object] = sb.as_dict()
    springback["command"] = None if sb.K is None else machine_command(design_file, out_dir, sb.K)
    return {
        "design": str(design_file),
        "scan": str(scan_file),
        "units": "mm",
        "scan_points": result.n_points,
        "pass": result.passed,
        "checks": [
            {
                "name": c.name,
                "value": c.value,
                "limit": c.limit,
                "relation": c.relation,
                "pass": c.passed,
            }
            for c in result.checks
        ],
        "complete": result.complete.summary(),
        "core": result.core.summary(),
        "radius": {
            "measured_mm": ax.radius,
            "design_mm": result.design_radius_mm,
            "spread_mm": None if not np.isfinite(ax.radius_mad) else ax.radius_mad,
            "surface_inlier_fraction": ax.inlier_fraction,
        },
        "registration": {
            "matrix_scan_to_design": reg.matrix.tolist(),
            "rms_mm": reg.rms_mm,
            "median_mm": reg.median_mm,
            "inlier_fraction": reg.inlier_fraction,
            "inlier_distance_mm": reg.inlier_distance_mm,
            "ok": reg.ok,
        },
        "trim": result.trim,
        "springback": springback,
        "settings": json.loads(result.config.model_dump_json()),
        "definitions": DEFINITIONS,
    }


def axis_csv(result: ValidationResult) -> str:
    """The resampled measured axis in the design frame with its deviation."""
    part = result.complete
    table = np.column_stack(
        [result.measured_s, part.measured, part.deviation, result.core_mask.astype(float)]
    )
    buf = io.StringIO()
    np.savetxt(buf, table, fmt=["%.3f", "%.4f", "%.4f", "%.4f", "%.4f", "%d"], delimiter=",",
               header="s_mm,x_mm,y_mm,z_mm,deviation_mm,core", comments="")  # fmt: skip
    return buf.getvalue()


def deviation_png(result: ValidationResult, dpi: int = 150) -> bytes:
    """Fig. 12: measured axis coloured by deviation, the design in grey, colour bar in mm."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    pts, dev = result.complete.measured, result.complete.deviation
    fig = Figure(figsize=(8, 6.5))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="3d")
    d = result.design_dense
    ax.plot(d[:, 0], d[:, 1], d[:, 2], color="0.55", lw=1.2, ls="--", label="design axis")
    segs = np.stack([pts[:-1], pts[1:]], axis=1)
    norm = Normalize(0.0, max(float(dev.max()), 1e-9))
    lines = Line3DCollection(segs, cmap=_CMAP, norm=norm, linewidths=3.0)
    lines.set_array(0.5 * (dev[:-1] + dev[1:]))
    ax.add_collection3d(lines)
    ends = pts[result.core_mask][[0, -1]]
    ax.scatter(*ends.T, color="k", s=45, marker="D", depthshade=False, label="core ends")
    allp = np.concatenate([pts, d])
    ax.set_xlim(allp[:, 0].min(), allp[:, 0].max())
    ax.set_ylim(allp[:, 1].min(), allp[:, 1].max())
    ax.set_zlim(allp[:, 2].min(), allp[:, 2].max())
    ax.set_box_aspect(np.ptp(allp, axis=0) + 1e-9)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    ax.legend(loc="upper left")
    fig.colorbar(lines, ax=ax, shrink=0.7, pad=0.12, label="local deviation (mm)")
    ax.set_title(
        f"Measured vs. design axis: max deviation {dev.max():.2f} mm "
        f"(core {result.core.deviation.max():.2f} mm)"
    )
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def deviation_html(result: ValidationResult, title: str) -> str:
    """Interactive 3-D view: registered cloud, design axis, measured axis by deviation."""
    import plotly.graph_objects as go

    pts, dev, s = result.complete.measured, result.complete.deviation, result.measured_s
    cloud, d = result.view_cloud, result.design_dense
    fig = go.Figure(
        [
            go.Scatter3d(x=cloud[:, 0], y=cloud[:, 1], z=cloud[:, 2], mode="markers",
                         marker={"size": 1, "color": "lightgray"}, opacity=0.4,
                         name="scan (registered)", hoverinfo="skip"),
            go.Scatter3d(x=d[:, 0], y=d[:, 1], z=d[:, 2], mode="lines",
                         line={"color": "gray", "width": 3, "dash": "dash"}, name="design axis"),
            go.Scatter3d(
                x=pts[:, 0], y=pts[:, 1], z=pts[:, 2], mode="lines+markers",
                line={"color": dev, "colorscale": "Jet", "width": 6},
                marker={"size": 2, "color": dev, "colorscale": "Jet",
                        "colorbar": {"title": {"text": "deviation (mm)"}}},
                customdata=np.column_stack([s, dev]), name="measured axis",
                hovertemplate="s %{customdata[0]:.1f} mm<br>deviation %{customdata[1]:.2f} mm",
            ),
        ]
    )  # fmt: skip
    fig.update_layout(title=title, scene={"aspectmode": "data"}, legend={"x": 0, "y": 1})
    return fig.to_html(include_plotlyjs=True, full_html=True)


def write_results(
    result: ValidationResult,
    out_dir: str | Path,
    design_file: str | Path,
    scan_file: str | Path,
) -> list[Path]:
    """Render every output, then write them atomically into ``out_dir``; returns the paths."""
    out_dir = Path(out_dir)
    doc = json.dumps(metrics(result, design_file, scan_file, out_dir), indent=2, allow_nan=False)
    rendered: dict[str, str | bytes] = {
        "metrics.json": doc + "\n",
        "axis.csv": axis_csv(result),
        "deviation.png": deviation_png(result),
        "deviation.html": deviation_html(result, f"{Path(scan_file).name} vs. "
                                         f"{Path(design_file).name}"),
    }  # fmt: skip
    written = []
    for name in FILES:
        data = rendered[name]
        target = out_dir / name
        if isinstance(data, bytes):
            atomic_write_bytes(target, data)
        else:
            atomic_write_text(target, data)
        written.append(target)
    return written
