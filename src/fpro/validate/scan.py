"""Simulated laser scans of a bent tube, so validation can be tested without a scanner.

The manufactured axis is the design's curvature and torsion scaled by springback factors and
re-integrated with the Frenet-Serret equations (Eq. 12, via the geometry integrator), with
straight lead-in and lead-out transition sections added before its start and after its end
(Section 4.4: free bending needs them to start and finish the bend). Around that axis the
tube surface is sampled and perturbed like a handheld scan: uneven density, occluded
patches, Gaussian noise, outliers, and an arbitrary rigid transform into the scanner frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from pydantic import BaseModel, ConfigDict, Field
from scipy.spatial.transform import Rotation

from fpro.validate.polyline import arc_length

if TYPE_CHECKING:
    from fpro.geometry.path import PipePath

#: Resolution of the occlusion mask on the tube's (arc length, angle) parameter plane.
_MASK_DS_MM = 1.0
_MASK_ANGLES = 72
#: Random density waves along the tube: wavelengths between these bounds, mm.
_DENSITY_WAVELENGTH_MM = (80.0, 400.0)


class ScanSimConfig(BaseModel):
    """Every perturbation of the simulated scan, with its default."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    kappa_factor: float = Field(
        0.95, gt=0, description="springback: manufactured curvature / designed curvature"
    )
    tau_factor: float = Field(
        0.97, gt=0, description="springback: manufactured torsion / designed torsion"
    )
    lead_in_mm: float = Field(40.0, ge=0, description="straight transition before the start, mm")
    lead_out_mm: float = Field(40.0, ge=0, description="straight transition after the end, mm")
    n_points: int = Field(100_000, ge=100, description="surface points in the cloud")
    noise_mm: float = Field(0.2, ge=0, description="std of isotropic Gaussian surface noise, mm")
    density_contrast: float = Field(
        3.0, ge=1, description="ratio of the densest to the sparsest surface density"
    )
    occlusion_fraction: float = Field(
        0.1, ge=0, lt=0.9, description="share of the tube surface hidden in patches"
    )
    patch_length_mm: float = Field(60.0, gt=0, description="mean occluded patch length, mm")
    patch_angle_deg: float = Field(
        120.0, gt=0, le=360, description="mean patch angular width, degrees"
    )
    outlier_fraction: float = Field(0.01, ge=0, lt=0.5, description="share of stray points")
    outlier_margin_mm: float = Field(
        50.0, ge=0, description="outliers fill the cloud's bounding box grown by this margin, mm"
    )
    transform: bool = Field(True, description="move the scan into a random scanner frame")
    translation_mm: float = Field(
        1000.0, ge=0, description="largest translation component of the transform, mm"
    )
    axis_spacing_mm: float = Field(0.5, gt=0, description="axis sampling of the tube, mm")
    seed: int = Field(0, description="random seed of every perturbation")


@dataclass(frozen=True)
class SimulatedScan:
    """A simulated cloud and its ground truth, both in the scanner frame."""

    points: np.ndarray  #: (n, 3) cloud, mm
    axis_s: np.ndarray  #: (m,) arc length of the true axis from the lead-in's start, mm
    axis_xyz: np.ndarray  #: (m, 3) true manufactured axis (with transitions), mm
    transform: np.ndarray  #: (4, 4) homogeneous design frame -> scanner frame
    radius: float  #: tube radius, mm
    lead_in_mm: float
    lead_out_mm: float
    config: ScanSimConfig


def _with_transitions(
    xyz: np.ndarray, frames: np.ndarray, cfg: ScanSimConfig
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Prepend/append straight sections along the end tangents, frames held constant.

    Returns ``(s, xyz, frames)`` with ``s`` the arc length from the lead-in's start.
    """
    n_in = int(np.ceil(cfg.lead_in_mm / cfg.axis_spacing_mm))
    n_out = int(np.ceil(cfg.lead_out_mm / cfg.axis_spacing_mm))
    u_in = np.linspace(cfg.lead_in_mm, 0.0, n_in, endpoint=False)
    u_out = np.linspace(cfg.lead_out_mm, 0.0, n_out, endpoint=False)[::-1]
    xyz = np.concatenate(
        [xyz[0] - u_in[:, None] * frames[0, 0], xyz, xyz[-1] + u_out[:, None] * frames[-1, 0]]
    )
    frames = np.concatenate(
        [np.repeat(frames[:1], n_in, 0), frames, np.repeat(frames[-1:], n_out, 0)]
    )
    return arc_length(xyz), xyz, frames


def _occlusion_mask(length: float, cfg: ScanSimConfig, rng: np.random.Generator) -> np.ndarray:
    """Boolean grid (arc length x angle), True where hidden, covering the target fraction."""
    ns = max(int(np.ceil(length / _MASK_DS_MM)), 1)
    mask = np.zeros((ns, _MASK_ANGLES), dtype=bool)
    if cfg.occlusion_fraction == 0:
        return mask
    s_grid = (np.arange(ns) + 0.5) * _MASK_DS_MM
    a_grid = (np.arange(_MASK_ANGLES) + 0.5) * (2 * np.pi / _MASK_ANGLES)
    half_angle = np.radians(cfg.patch_angle_deg) / 2
    while mask.mean() < cfg.occlusion_fraction:
        sc, ac = rng.uniform(0, length), rng.uniform(0, 2 * np.pi)
        hl = cfg.patch_length_mm / 2 * rng.uniform(0.5, 1.5)
        ha = min(half_angle * rng.uniform(0.5, 1.5), np.pi)
        in_s = np.abs(s_grid - sc) < hl
        in_a = np.abs((a_grid - ac + np.pi) % (2 * np.pi) - np.pi) < ha
        mask |= in_s[:, None] & in_a[None, :]
    return mask


class _DensityField:
    """Relative surface density in [1/contrast, 1]: two random smooth waves in (s, phi)."""

    def __init__(self, cfg: ScanSimConfig, rng: np.random.Generator) -> None:
        self.contrast = cfg.density_contrast
        self.k = 2 * np.pi / rng.uniform(*_DENSITY_WAVELENGTH_MM, size=2)
        self.phase_s = rng.uniform(0, 2 * np.pi, 2)
        self.phase_a = rng.uniform(0, 2 * np.pi, 2)

    def __call__(self, s: np.ndarray, phi: np.ndarray) -> np.ndarray:
        g = sum(
            np.cos(self.k[i] * s + self.phase_s[i]) * np.cos((i + 1) * phi + self.phase_a[i])
            for i in range(2)
        )
        return self.contrast ** ((g / 2.0 - 1.0) / 2.0)


def simulate_cloud(
    xyz: np.ndarray, frames: np.ndarray, radius: float, cfg: ScanSimConfig
) -> SimulatedScan:
    """Scan of a tube of ``radius`` around an axis sampled finely (``cfg.axis_spacing_mm``)
    as points ``xyz (m, 3)`` with frames ``(m, 3, 3)`` (rows T, N, B), in the design frame.

    The transitions of ``cfg`` are added to the axis; ``cfg.kappa_factor``/``tau_factor`` are
    not applied here (see :func:`simulate_design`).
    """
    rng = np.random.default_rng(cfg.seed)
    s, xyz, frames = _with_transitions(xyz, frames, cfg)
    length = float(s[-1])
    mask = _occlusion_mask(length, cfg, rng)
    # Curvature along the axis for the exact area element r (1 - kappa r cos(phi)) of a bend.
    tang = frames[:, 0]
    kappa = np.linalg.norm(np.gradient(tang, s, axis=0), axis=1)
    density = _DensityField(cfg, rng)
    keep_share = max(1.0 - cfg.occlusion_fraction, 0.05) / cfg.density_contrast
    points: list[np.ndarray] = []
    n_have = 0
    while n_have < cfg.n_points:
        n_try = int(1.3 * (cfg.n_points - n_have) / keep_share) + 100
        sc = rng.uniform(0, length, n_try)
        phi = rng.uniform(0, 2 * np.pi, n_try)
        i = np.clip(np.searchsorted(s, sc) - 1, 0, len(s) - 2)
        w = ((sc - s[i]) / (s[i + 1] - s[i]))[:, None]
        centre = (1 - w) * xyz[i] + w * xyz[i + 1]
        t = (1 - w) * frames[i, 0] + w * frames[i + 1, 0]
        t /= np.linalg.norm(t, axis=1, keepdims=True)
        n = (1 - w) * frames[i, 1] + w * frames[i + 1, 1]
        n -= np.sum(n * t, axis=1, keepdims=True) * t
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        b = np.cross(t, n)
        area = 1.0 - np.minimum(kappa[i] * radius, 0.99) * np.cos(phi)
        accept = rng.uniform(0, 1.0, n_try) < area * density(sc, phi)
        cell_s = np.minimum((sc / _MASK_DS_MM).astype(int), mask.shape[0] - 1)
        cell_a = np.minimum((phi / (2 * np.pi) * _MASK_ANGLES).astype(int), _MASK_ANGLES - 1)
        accept &= ~mask[cell_s, cell_a]
        surface = centre + radius * (np.cos(phi)[:, None] * n + np.sin(phi)[:, None] * b)
        points.append(surface[accept])
        n_have += int(accept.sum())
    cloud = np.concatenate(points)[: cfg.n_points]
    cloud = cloud + rng.normal(0.0, cfg.noise_mm, cloud.shape) if cfg.noise_mm else cloud
    n_out = round(cfg.outlier_fraction * cfg.n_points / (1 - cfg.outlier_fraction))
    lo = cloud.min(axis=0) - cfg.outlier_margin_mm
    hi = cloud.max(axis=0) + cfg.outlier_margin_mm
    cloud = np.concatenate([cloud, rng.uniform(lo, hi, (n_out, 3))])
    cloud = cloud[rng.permutation(len(cloud))]
    matrix = np.eye(4)
    if cfg.transform:
        matrix[:3, :3] = Rotation.random(random_state=rng).as_matrix()
        matrix[:3, 3] = rng.uniform(-cfg.translation_mm, cfg.translation_mm, 3)
    rot, shift = matrix[:3, :3], matrix[:3, 3]
    return SimulatedScan(
        points=cloud @ rot.T + shift,
        axis_s=s,
        axis_xyz=xyz @ rot.T + shift,
        transform=matrix,
        radius=float(radius),
        lead_in_mm=cfg.lead_in_mm,
        lead_out_mm=cfg.lead_out_mm,
        config=cfg,
    )


def simulate_design(path: PipePath, cfg: ScanSimConfig) -> SimulatedScan:
    """Scan of the pipe made from ``path`` with springback: kappa and tau nodes scaled by
    ``cfg.kappa_factor`` and ``cfg.tau_factor`` and re-integrated from the design's start
    pose (Eq. 12); the Hermite profile is linear in its node values, so scaling the nodes
    scales kappa(s) and tau(s)."""
    from fpro.validate.springback import springback_path

    made = springback_path(path, cfg.kappa_factor, cfg.tau_factor).sample(cfg.axis_spacing_mm)
    return simulate_cloud(made.xyz, made.frames, path.diameter / 2.0, cfg)


def truth_paths(scan_path: str | Path) -> tuple[Path, Path]:
    """Where the true axis (CSV) and the ground truth (JSON) of a simulated scan are written."""
    scan_path = Path(scan_path)
    return scan_path.with_suffix(".axis.csv"), scan_path.with_suffix(".truth.json")
