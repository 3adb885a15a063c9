"""Registration of a scanned axis to the design axis (rigid, scanner frame -> design frame).

The axis is extracted in the scanner frame first (the detection-sphere march needs no
design), so registration works on two curves: exact point-to-curve distances and no
sampling noise of a surface grid.

1. **Coarse, by arc length.** Bending keeps the centre line's length, so a point at arc
   length ``u`` on the measured axis faces the design at ``s = u - delta`` for one unknown
   shift ``delta`` (the lead-in) and one of the two directions of travel. For each
   direction and a grid of shifts the best rigid motion of the corresponding points
   (Kabsch, ``trimesh.registration.procrustes``) is found; the lowest RMS wins. Matching
   centroids and principal axes (PCA) instead was tried first and rejected: with 8 %
   springback on a strongly curved pipe, a flipped PCA candidate had the lower ICP cost.
2. **ICP.** Closest points on the design polyline; pairs whose foot point is an end of
   the design (the measured axis runs past it: lead-in/out transitions) and gross
   mismatches (farther than ``trim_factor`` times the median distance) are dropped, then
   the best rigid motion of the pairs (Kabsch) is applied, until the motion is tiny. A
   tighter distance trim was tried and rejected: it let ICP drift to fitting only part of
   a springback-deformed axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, ConfigDict, Field
from trimesh.registration import procrustes

from fpro.validate.polyline import Polyline, interpolate, resample


class RegistrationConfig(BaseModel):
    """ICP settings of the axis registration."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    spacing_mm: float = Field(2.0, gt=0, description="arc-length resampling of the axis")
    shift_step_mm: float = Field(5.0, gt=0, description="grid step of the coarse shift")
    shift_margin: float = Field(
        0.15, ge=0, description="coarse shifts beyond the length difference, x design length"
    )
    min_overlap: float = Field(
        0.5, gt=0, le=1, description="least overlap of a coarse candidate, x design length"
    )
    iterations: int = Field(100, ge=1, description="ICP iterations of the final refinement")
    trim_factor: float = Field(5.0, gt=1, description="pairs beyond this x median are dropped")
    min_trim_mm: float = Field(0.5, gt=0, description="floor of the trimming distance, mm")
    converged_mm: float = Field(1e-4, gt=0, description="stop when points move less, mm")
    min_inlier_fraction: float = Field(
        0.5, gt=0, le=1, description="share of axis points near the design for a success"
    )


@dataclass(frozen=True)
class Registration:
    """Rigid map from the scanner frame to the design frame and its quality."""

    matrix: np.ndarray  #: (4, 4) homogeneous, scanner -> design
    rms_mm: float  #: RMS distance of the registered axis points to the design curve
    median_mm: float  #: median of those distances
    inlier_fraction: float  #: share within ``inlier_distance`` of the design curve
    inlier_distance_mm: float
    ok: bool  #: inlier_fraction >= min_inlier_fraction

    def apply(self, points: np.ndarray) -> np.ndarray:
        return points @ self.matrix[:3, :3].T + self.matrix[:3, 3]


def _apply(matrix: np.ndarray, points: np.ndarray) -> np.ndarray:
    return points @ matrix[:3, :3].T + matrix[:3, 3]


def _icp(
    points: np.ndarray,
    design: Polyline,
    matrix: np.ndarray,
    iterations: int,
    cfg: RegistrationConfig,
) -> np.ndarray:
    """Trimmed point-to-curve ICP from ``matrix``."""
    for _ in range(iterations):
        moved = _apply(matrix, points)
        near = design.closest(moved)
        # A foot point on an end of the design means the axis runs past it (transition).
        inside = (near.s > 0.0) & (near.s < design.length)
        limit = max(cfg.trim_factor * np.median(near.distance[inside]), cfg.min_trim_mm)
        keep = inside & (near.distance <= limit)
        if keep.sum() < 3:
            break
        step = procrustes(
            moved[keep], near.point[keep], reflection=False, scale=False, return_cost=False
        )
        matrix = step @ matrix
        if np.max(np.linalg.norm(_apply(step, moved) - moved, axis=1)) < cfg.converged_mm:
            break
    return matrix


@dataclass(frozen=True)
class ArcLengthFit:
    """Best rigid fit of a measured curve to a reference by arc-length correspondence."""

    cost: float  #: mean square distance (mm^2) times m / overlap
    matrix: np.ndarray  #: (4, 4) measured -> reference
    reversed: bool  #: the measured curve runs against the reference
    shift: int  #: measured index i (after reversal) faces reference index i - shift
    overlap: tuple[int, int]  #: measured index range [lo, hi) that faces the reference


def fit_by_arc_length(
    points: np.ndarray, ref: np.ndarray, step: float, cfg: RegistrationConfig
) -> ArcLengthFit:
    """Search both directions and a grid of shifts; ``points (n, 3)`` and ``ref (m, 3)``
    are sampled at the same arc-length ``step``."""
    n, m = len(points), len(ref)
    margin = int(np.ceil(cfg.shift_margin * m))
    stride = max(round(cfg.shift_step_mm / step), 1)
    min_overlap = max(int(cfg.min_overlap * min(n, m)), 3)
    best = ArcLengthFit(np.inf, np.eye(4), False, 0, (0, 0))
    for flip, cand in ((False, points), (True, points[::-1])):
        for shift in range(min(0, n - m) - margin, max(0, n - m) + margin + 1, stride):
            lo, hi = max(shift, 0), min(shift + m, n)
            if hi - lo < min_overlap:
                continue
            a, b = cand[lo:hi], ref[lo - shift : hi - shift]
            matrix, _, mse = procrustes(a, b, reflection=False, scale=False, return_cost=True)
            # A shorter overlap fits more easily: weigh the mean square by the shortfall.
            cost = float(mse) * m / (hi - lo)
            if cost < best.cost:
                best = ArcLengthFit(cost, matrix, flip, shift, (lo, hi))
    return best


def register_axis(
    axis_xyz: np.ndarray,
    design: Polyline,
    inlier_distance: float,
    cfg: RegistrationConfig | None = None,
    correspondence: tuple[bool, float] | None = None,
) -> Registration:
    """Rigidly register a measured axis ``(m, 3)`` (scanner frame) onto ``design``.

    ``inlier_distance`` (mm, e.g. the pipe diameter) sets what counts as matched for the
    success flag. ``correspondence = (reversed, shift_mm)`` fixes the coarse arc-length
    match (measured arc length ``u``, after reversal, faces design ``s = u - shift_mm``),
    e.g. from the springback fit, whose model removes the shape change that can make the
    design's own best match ambiguous; without it (or when it matches fewer than 3 points)
    both directions and all shifts are searched.
    """
    cfg = cfg or RegistrationConfig()
    u, pts = resample(axis_xyz, cfg.spacing_mm)
    sel = np.zeros(len(u), dtype=bool)
    if correspondence is not None:
        flip, shift = correspondence
        cand = pts[::-1] if flip else pts
        s = u - shift
        sel = (s >= 0.0) & (s <= design.length)
    if sel.sum() >= 3:
        ref = interpolate(design.s, design.xyz, s[sel])
        matrix = procrustes(cand[sel], ref, reflection=False, scale=False, return_cost=False)
    else:
        # The design at the same step as the resampled axis: index shifts are arc lengths.
        step = float(u[1]) if len(u) > 1 else cfg.spacing_mm
        ref = interpolate(design.s, design.xyz, np.arange(0.0, design.length + 1e-9, step))
        matrix = fit_by_arc_length(pts, ref, step, cfg).matrix
    matrix = _icp(pts, design, matrix, cfg.iterations, cfg)
    dist = design.closest(_apply(matrix, pts)).distance
    inliers = float(np.mean(dist <= inlier_distance))
    return Registration(
        matrix=matrix,
        rms_mm=float(np.sqrt(np.mean(dist**2))),
        median_mm=float(np.median(dist)),
        inlier_fraction=inliers,
        inlier_distance_mm=float(inlier_distance),
        ok=inliers >= cfg.min_inlier_fraction,
    )
