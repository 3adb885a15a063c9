"""Central-axis extraction from a tube point cloud: the iterative detection-sphere method.

Section 4.4 extracts the scanned pipe's axis "using an iterative detection sphere method"
(paper ref. [39], not reproduced in the text). The variant implemented here:

1. **Seed.** At a surface point, the axis direction is the direction most orthogonal to the
   local surface normals (smallest eigenvector of ``sum n n^T`` over the points in a sphere);
   the seed centre comes from a circle fit in the cross-section through the point. Random
   cloud points are tried until one gives every slab below (not at a gap or an end).
2. **Detection sphere.** Around the predicted centre ``c`` (current tangent ``t``), take the
   cloud points inside a sphere of radius ``rho`` (a multiple of the tube radius, so other
   parts of the pipe passing nearby stay out).
3. **Local axis.** Cut the sphere's points by thin slabs perpendicular to ``t`` at a few
   offsets ``o`` along ``t`` and fit a circle robustly in each (algebraic start, then a
   geometric Gauss-Newton fit with Tukey-biweight IRLS against noise and outliers; on a
   short visible arc, the occluded case, the radius is held at the running estimate). A
   slab cut by the tube's end, or with too little arc, too much noise or the wrong radius,
   is left out. A quadratic through the slab centres, weighted by their standard errors,
   gives the local axis point ``q(0)`` and tangent ``q'(0)``, unbiased on bends. The fit is
   repeated at the corrected pose until it settles.
4. **Step.** Predict the next centre ``h`` further along the local quadratic. A sphere
   without a usable cross-section on both sides of the centre is a gap (occlusion): the
   prediction follows a quadratic through the last centres for up to ``max_gap``; then the
   march declares the tube's end and extends the axis to the last surface points.

The march runs both ways from the seed, so it ends at both ends of the cloud.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from numba import njit
from pydantic import BaseModel, ConfigDict, Field
from scipy.spatial import cKDTree

from fpro.errors import FproError
from fpro.validate.polyline import Polyline, arc_length, resample

#: Tukey biweight tuning constant (95 % efficiency for Gaussian noise).
_TUKEY_C = 4.685
#: Consistency factor of the median absolute deviation for a Gaussian.
_MAD_TO_SIGMA = 1.4826
#: Angular bins used to measure how much of a cross-section circle is covered by points.
_COVERAGE_BINS = 16
#: Neighbours used for the local-PCA surface normals of the seed.
_NORMAL_NEIGHBOURS = 12
#: Floor of a slab centre's standard error, x radius (keeps the weights finite).
_SD_FLOOR = 1e-3
#: A slab centre off the local quadratic by more than this many standard errors (and more
#: than the floor, x radius) is dropped as an outlier.
_SLAB_OUTLIER = 4.0
_SLAB_OUTLIER_FLOOR = 0.04
#: Centres of the march used to extrapolate across a gap.
_HISTORY = 6
#: Local-axis passes: at most this many; converged when the centre moves less than
#: _CONVERGED x r; the detection sphere is queried again after a move of _REQUERY x rho.
_MAX_PASSES = 5
_CONVERGED = 0.02
_REQUERY = 0.1
#: A slab whose points' mean offset is off its middle by this share of the half width w is
#: cut by the tube's end (uniform points: the mean's standard error is 0.58 w / sqrt(n)).
_SLAB_TRUNCATED = 0.35
#: Tail search: surface band half-width in noise sigmas, and rank of the reach point.
_TAIL_SIGMAS = 5.0
_TAIL_RANK = 3


class NotATubeError(FproError):
    """The cloud holds no tube of the expected radius (raised by :func:`extract_axis`)."""


class AxisConfig(BaseModel):
    """Parameters of the detection-sphere axis extraction; lengths are multiples of the radius
    guess ``r`` so the defaults hold for any tube size."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    sphere_factor: float = Field(2.0, gt=1.2, description="detection sphere radius rho / r")
    slab_half_width_factor: float = Field(0.25, gt=0, description="slab half thickness / r")
    slabs: int = Field(5, ge=3, description="slabs per sphere (odd: one through the centre)")
    slab_span: float = Field(
        0.7, gt=0, le=0.95, description="outermost slab offset / sqrt(rho^2 - r^2)"
    )
    step_factor: float = Field(0.5, gt=0, description="march step h / r")
    max_gap_factor: float = Field(6.0, ge=0, description="longest bridged gap / r")
    min_slab_points: int = Field(12, ge=5, description="points needed for a slab circle fit")
    min_coverage: float = Field(
        0.18, gt=0, le=1, description="least covered share of a slab circle's angle"
    )
    full_arc: float = Field(
        0.5, gt=0, le=1, description="below this covered share the slab radius is held"
    )
    radius_tolerance: float = Field(
        0.35, gt=0, lt=1, description="accepted relative deviation of a slab radius from r"
    )
    max_noise: float = Field(
        0.05, gt=0, description="largest robust residual sigma of a slab circle / r"
    )
    min_surface_inliers: float = Field(
        0.3, gt=0, le=1, description="least share of points on the tube around the axis"
    )
    irls_iterations: int = Field(8, ge=1, description="IRLS iterations of a slab circle fit")
    max_turn_deg: float = Field(30.0, gt=0, lt=90, description="largest tangent change a step")
    max_sphere_points: int = Field(2000, ge=100, description="sphere points used (subsampled)")
    max_points: int = Field(300_000, ge=1000, description="cloud points used (subsampled)")
    radius_points: int = Field(
        50_000, ge=1000, description="points used for the radius estimate (subsampled)"
    )
    seed_tries: int = Field(20, ge=1, description="seed points tried before giving up")
    random_seed: int = Field(0, description="seed of the subsampling and of the seed points")


@dataclass(frozen=True)
class Axis:
    """An extracted axis with the tube radius estimated around it."""

    xyz: np.ndarray  #: (m, 3) axis points in marching order, mm
    radius: float  #: median distance of the surface points to the axis, mm
    radius_mad: float  #: scaled median absolute deviation of those distances, mm
    inlier_fraction: float  #: fraction of cloud points within 3 sigma of the tube surface


@njit(cache=True)
def _fit_circle(
    x: np.ndarray, y: np.ndarray, cx: float, cy: float, r: float, iters: int, fixed: bool
) -> tuple[float, float, float, float, float, float]:
    """Robust 2-D circle fit from ``(cx, cy, r)``: Gauss-Newton on ``|p - c| - r`` with
    Tukey-biweight IRLS; ``fixed`` keeps the radius (well posed on a short arc).

    Returns ``(cx, cy, r, scale, coverage, sd)``: ``scale`` the robust residual sigma,
    ``coverage`` the share of angular bins holding inliers, ``sd`` the centre's standard
    error; ``r <= 0`` flags a failed fit.
    """
    n = x.shape[0]
    k = 2 if fixed else 3
    floor = 1e-3 * r
    scale = floor
    res = np.empty(n)
    jtj = np.zeros((k, k))
    for _ in range(iters):
        for i in range(n):
            res[i] = np.hypot(x[i] - cx, y[i] - cy) - r
        scale = max(_MAD_TO_SIGMA * np.median(np.abs(res)), floor)
        thr = _TUKEY_C * scale
        jtj = np.zeros((k, k))
        jtr = np.zeros(k)
        for i in range(n):
            u = res[i] / thr
            if abs(u) >= 1.0:
                continue
            w = (1.0 - u * u) ** 2
            d = max(np.hypot(x[i] - cx, y[i] - cy), 1e-12)
            jac = (-(x[i] - cx) / d, -(y[i] - cy) / d, -1.0)
            for a in range(k):
                jtr[a] += w * jac[a] * res[i]
                for b in range(k):
                    jtj[a, b] += w * jac[a] * jac[b]
        if abs(np.linalg.det(jtj)) < 1e-18:
            return 0.0, 0.0, -1.0, scale, 0.0, np.inf
        step = np.linalg.solve(jtj, -jtr)
        cx += step[0]
        cy += step[1]
        if not fixed:
            r += step[2]
        if not (r > 0 and np.isfinite(cx + cy + r)):
            return 0.0, 0.0, -1.0, scale, 0.0, np.inf
        if np.sum(np.abs(step)) < 1e-7 * r:
            break
    cov = np.linalg.inv(jtj) * scale * scale
    occupied = np.zeros(_COVERAGE_BINS, dtype=np.bool_)
    for i in range(n):
        if abs(np.hypot(x[i] - cx, y[i] - cy) - r) < 3.0 * scale:
            ang = np.arctan2(y[i] - cy, x[i] - cx)
            b = int((ang + np.pi) / (2 * np.pi) * _COVERAGE_BINS) % _COVERAGE_BINS
            occupied[b] = True
    return cx, cy, r, scale, occupied.sum() / _COVERAGE_BINS, np.sqrt(cov[0, 0] + cov[1, 1])


@njit(cache=True)
def _kasa(x: np.ndarray, y: np.ndarray, r0: float) -> tuple[float, float, float]:
    """Algebraic (Kasa) circle ``x^2 + y^2 + D x + E y + F = 0``; ``(0, 0, r0)`` when it is
    degenerate or implausible (the slab is centred near the predicted axis)."""
    ata = np.zeros((3, 3))
    atb = np.zeros(3)
    for i in range(x.shape[0]):
        row = (x[i], y[i], 1.0)
        rhs = -(x[i] * x[i] + y[i] * y[i])
        for a in range(3):
            atb[a] += row[a] * rhs
            for b in range(3):
                ata[a, b] += row[a] * row[b]
    if abs(np.linalg.det(ata)) > 1e-12:
        sol = np.linalg.solve(ata, atb)
        kx, ky = -0.5 * sol[0], -0.5 * sol[1]
        rr = kx * kx + ky * ky - sol[2]
        if rr > 0 and abs(np.sqrt(rr) - r0) < 0.5 * r0 and kx * kx + ky * ky < r0 * r0:
            return kx, ky, np.sqrt(rr)
    return 0.0, 0.0, r0


@njit(cache=True)
def _fit_slabs(
    rel: np.ndarray,
    t: np.ndarray,
    e1: np.ndarray,
    e2: np.ndarray,
    offsets: np.ndarray,
    half_width: float,
    r0: float,
    iters: int,
    min_points: int,
    full_arc: float,
) -> np.ndarray:
    """Circle fits in slabs ``|rel . t - o| < half_width``.

    Rows ``(ok, cx, cy, r, scale, coverage, sd)``. A slab whose points cover less than
    ``full_arc`` of the circle is refitted with the radius held at ``r0``. A slab whose
    points crowd to one face (mean offset more than ``_SLAB_TRUNCATED`` of the half width
    from its middle) is cut by the tube's end and left out.
    """
    along = rel @ t  # rel, t, e1, e2 are C-contiguous (see _Extractor.local_axis)
    u = rel @ e1
    v = rel @ e2
    out = np.zeros((offsets.shape[0], 7))
    for j in range(offsets.shape[0]):
        mask = np.abs(along - offsets[j]) < half_width
        if mask.sum() < min_points:
            continue
        if abs(np.mean(along[mask]) - offsets[j]) > _SLAB_TRUNCATED * half_width:
            continue
        x, y = u[mask], v[mask]
        cx, cy, r = _kasa(x, y, r0)
        fit = _fit_circle(x, y, cx, cy, r, iters, False)
        if fit[4] < full_arc or fit[2] <= 0:
            start = (fit[0], fit[1]) if fit[2] > 0 else (cx, cy)
            fit = _fit_circle(x, y, start[0], start[1], r0, iters, True)
        if fit[2] > 0:
            out[j, 0] = 1.0
            out[j, 1:] = fit
    return out


def _basis(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing ``t`` to a right-handed orthonormal frame."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(t[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(t, helper)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(t, e1)


@dataclass(frozen=True)
class _LocalAxis:
    centre: np.ndarray  #: q(0), axis point at the sphere
    tangent: np.ndarray  #: unit q'(0), oriented like the march
    coeffs: np.ndarray  #: (3, 3) rows q0, q1, q2 of q(o) = q0 + q1 o + q2 o^2 (o: slab offset)
    radius: float
    scale: float  #: median robust residual sigma of the slab circles (surface noise)
    slabs: int  #: slab circles used

    def predict(self, distance: float) -> tuple[np.ndarray, np.ndarray]:
        """Point and unit tangent ``distance`` mm further along the local quadratic."""
        q0, q1, q2 = self.coeffs
        o = distance / max(float(np.linalg.norm(q1)), 1e-12)
        point = q0 + q1 * o + q2 * o * o
        tangent = q1 + 2.0 * q2 * o
        return point, tangent / np.linalg.norm(tangent)


class _Extractor:
    """Holds the cloud, its k-d tree and the derived lengths for one extraction."""

    def __init__(self, points: np.ndarray, radius_guess: float, cfg: AxisConfig) -> None:
        self.cfg = cfg
        self.r0 = float(radius_guess)
        self.rng = np.random.default_rng(cfg.random_seed)
        if len(points) > cfg.max_points:
            points = points[self.rng.choice(len(points), cfg.max_points, replace=False)]
        else:
            points = points[self.rng.permutation(len(points))]
        self.points = np.ascontiguousarray(points, dtype=np.float64)
        self.tree = cKDTree(self.points)
        self.rho = cfg.sphere_factor * self.r0
        self.half_width = cfg.slab_half_width_factor * self.r0
        self.step = cfg.step_factor * self.r0
        self.max_gap = cfg.max_gap_factor * self.r0
        span = cfg.slab_span * np.sqrt(self.rho**2 - self.r0**2)
        self.offsets = np.linspace(-span, span, cfg.slabs)
        self.cos_turn = np.cos(np.radians(cfg.max_turn_deg))

    def sphere(self, centre: np.ndarray) -> np.ndarray:
        idx = np.asarray(self.tree.query_ball_point(centre, self.rho), dtype=np.int64)
        if len(idx) > self.cfg.max_sphere_points:
            # The cloud is shuffled once, so a stride is an unbiased subsample.
            idx = idx[:: int(np.ceil(len(idx) / self.cfg.max_sphere_points))]
        return self.points[idx]

    def local_axis(self, centre: np.ndarray, t: np.ndarray, r: float) -> _LocalAxis | None:
        """Slab circles -> quadratic local axis near ``centre``; None if unusable.

        The quadratic is weighted by each slab centre's standard error; the worst slab is
        dropped once when it lies off the quadratic by more than its error allows. The fit
        is repeated at the corrected pose (at least twice, at most ``_MAX_PASSES``) until the
        centre moves less than ``_CONVERGED`` x r, so a poor prediction (after a gap) is
        pulled onto the tube; the sphere is queried again when the centre moved far.
        """
        local: _LocalAxis | None = None
        queried = centre
        pts = self.sphere(centre)
        for n_pass in range(_MAX_PASSES):
            if np.linalg.norm(centre - queried) > _REQUERY * self.rho:
                queried, pts = centre, self.sphere(centre)
            e1, e2 = _basis(t)
            rel = np.ascontiguousarray(pts - centre)
            t = np.ascontiguousarray(t)
            rows = _fit_slabs(
                rel, t, e1, e2, self.offsets, self.half_width, r,
                self.cfg.irls_iterations, self.cfg.min_slab_points, self.cfg.full_arc,
            )  # fmt: skip
            ok = (
                (rows[:, 0] > 0)
                & (np.abs(rows[:, 3] - self.r0) < self.cfg.radius_tolerance * self.r0)
                & (rows[:, 5] >= self.cfg.min_coverage)
                & (rows[:, 4] < self.cfg.max_noise * self.r0)
            )
            centres = centre + self.offsets[:, None] * t + rows[:, 1:2] * e1 + rows[:, 2:3] * e2
            sd = np.maximum(rows[:, 6], _SD_FLOOR * self.r0)
            coeffs = self._quadratic(ok, centres, sd)
            if coeffs is None:
                return None
            o = self.offsets
            off = np.linalg.norm(centres - np.polynomial.polynomial.polyval(o, coeffs.T).T, axis=1)
            limit = np.maximum(_SLAB_OUTLIER * sd, _SLAB_OUTLIER_FLOOR * self.r0)
            worst = int(np.argmax(np.where(ok, off / limit, 0.0)))
            if ok[worst] and off[worst] > limit[worst]:
                ok[worst] = False
                coeffs = self._quadratic(ok, centres, sd)
                if coeffs is None:
                    return None
            tangent = coeffs[1] / np.linalg.norm(coeffs[1])
            if tangent @ t < self.cos_turn:
                return None
            r = float(np.median(rows[ok, 3]))
            scale = float(np.median(rows[ok, 4]))
            local = _LocalAxis(coeffs[0], tangent, coeffs, r, scale, int(ok.sum()))
            moved = float(np.linalg.norm(local.centre - centre))
            centre, t = local.centre, tangent
            if n_pass >= 1 and moved < _CONVERGED * self.r0:
                break
        return local

    def _quadratic(self, ok: np.ndarray, centres: np.ndarray, sd: np.ndarray) -> np.ndarray | None:
        """Weighted fit q(o) through the usable slab centres, rows q0, q1, q2; None when
        fewer than two slabs or not on both sides of the sphere's centre."""
        o = self.offsets[ok]
        if ok.sum() < 2 or o.min() > 0 or o.max() < 0:
            return None
        deg = 2 if ok.sum() >= 3 else 1
        coeffs = np.polynomial.polynomial.polyfit(o, centres[ok], deg, w=1.0 / sd[ok])
        return coeffs if deg == 2 else np.vstack([coeffs, np.zeros(3)])

    def seed(self, point: np.ndarray) -> _LocalAxis | None:
        """Local axis through the cross-section of a surface point, direction from normals."""
        pts = self.sphere(point)
        if len(pts) < 3 * self.cfg.min_slab_points:
            return None
        k = min(_NORMAL_NEIGHBOURS, len(pts))
        _, nb = cKDTree(pts).query(pts, k=k)
        nbh = pts[nb] - pts[nb].mean(axis=1, keepdims=True)
        _, vecs = np.linalg.eigh(np.einsum("nki,nkj->nij", nbh, nbh))
        normals = vecs[:, :, 0]
        _, axes = np.linalg.eigh(normals.T @ normals)
        t = np.ascontiguousarray(axes[:, 0])
        # Centre guess: the cross-section circle through the point, fitted around the point.
        e1, e2 = _basis(t)
        rel = pts - point
        rows = _fit_slabs(
            rel, t, e1, e2, np.zeros(1), self.half_width, self.r0,
            self.cfg.irls_iterations, self.cfg.min_slab_points, self.cfg.full_arc,
        )  # fmt: skip
        if rows[0, 0] == 0:
            return None
        centre = point + rows[0, 1] * e1 + rows[0, 2] * e2
        local = None
        for _ in range(2):
            local = self.local_axis(centre, t, self.r0)
            if local is None:
                return None
            centre, t = local.centre, local.tangent
        return local

    def march(self, start: _LocalAxis, direction: float) -> tuple[list[np.ndarray], list[float]]:
        """Axis points from ``start`` (excluded) to the end of the tube along ``direction``."""
        flip = np.array([[1.0], [direction], [1.0]])  # q(o) -> q(direction * o)
        local = dataclasses.replace(
            start, tangent=direction * start.tangent, coeffs=start.coeffs * flip
        )
        out: list[np.ndarray] = []
        radii: list[float] = []
        gap = 0.0
        r = start.radius
        while True:
            if gap > 0 and len(out) >= 3:
                centre, t = _extrapolate(out[-_HISTORY:], gap + self.step)
            else:
                centre, t = local.predict(gap + self.step)
            fit = self.local_axis(centre, t, r)
            if fit is None:
                gap += self.step
                if gap > self.max_gap:
                    break
                continue
            if fit.tangent @ local.tangent < 0:
                break
            local, gap = fit, 0.0
            out.append(local.centre)
            radii.append(local.radius)
            r = float(np.median(radii[-9:]))
        out.extend(self.tail(local, r))
        return out, radii

    def tail(self, local: _LocalAxis, r: float) -> list[np.ndarray]:
        """Axis points from the last fitted centre to the last surface points beyond it.

        Where the march stopped early (the tube's end is heavily occluded), the surface
        points ahead still show how far the tube goes: the reach is the farthest point near
        the tube surface around the local quadratic that is joined to the centre without a
        gap longer than a step. Near the surface means within ``_TAIL_SIGMAS`` noise sigmas
        of the radius, and the ``_TAIL_RANK``-th farthest such point counts, so a stray point
        or two cannot stretch the axis.
        """
        reach_radius = self.max_gap + self.rho
        idx = np.asarray(self.tree.query_ball_point(local.centre, reach_radius), dtype=np.int64)
        pts = self.points[idx]
        q0, q1, q2 = local.coeffs
        o = (pts - local.centre) @ local.tangent / max(float(np.linalg.norm(q1)), 1e-12)
        foot = q0 + np.outer(o, q1) + np.outer(o * o, q2)
        radial = np.linalg.norm(pts - foot, axis=1)
        band = max(_TAIL_SIGMAS * local.scale, _SD_FLOOR * r)
        on_tube = (o > 0) & (np.abs(radial - r) < band)
        along = np.sort(o[on_tube] * np.linalg.norm(q1))
        jumps = np.flatnonzero(np.diff(np.concatenate([[0.0], along])) > self.step)
        joined = along[: jumps[0]] if len(jumps) else along
        if len(joined) < _TAIL_RANK:
            return []
        reach = float(joined[-_TAIL_RANK])
        distances = [*np.arange(self.step, reach, self.step), reach]
        return [local.predict(d)[0] for d in distances]


def _extrapolate(centres: list[np.ndarray], distance: float) -> tuple[np.ndarray, np.ndarray]:
    """Point and unit tangent ``distance`` beyond the last of ``centres`` on a quadratic
    through them (by chord length): bridges a gap with the curvature of the march so far."""
    pts = np.asarray(centres)
    u = arc_length(pts)
    u -= u[-1]
    coeffs = np.polynomial.polynomial.polyfit(u, pts, 2)
    point = np.polynomial.polynomial.polyval(distance, coeffs)
    tangent = coeffs[1] + 2.0 * coeffs[2] * distance
    return point, tangent / np.linalg.norm(tangent)


def extract_axis(
    points: np.ndarray,
    radius_guess: float,
    cfg: AxisConfig | None = None,
    seed_point: np.ndarray | None = None,
) -> Axis:
    """Extract the central axis of a tube cloud ``(n, 3)`` whose radius is about
    ``radius_guess`` (same units as the cloud).

    ``seed_point`` picks where the march starts: the cloud points nearest to it are tried
    as seeds in turn (default: random cloud points). The first seed whose sphere yields
    every slab circle is taken (else the best). Raises :class:`NotATubeError` when no seed
    yields a tube cross-section of about the guessed radius.
    """
    cfg = cfg or AxisConfig()
    points = np.asarray(points, dtype=np.float64)
    if len(points) < 3 * cfg.min_slab_points:
        raise NotATubeError(f"only {len(points)} points: too few for a tube")
    ex = _Extractor(points, radius_guess, cfg)
    if seed_point is None:
        candidates = np.arange(min(cfg.seed_tries, len(ex.points)))  # the cloud is shuffled
    else:
        k = min(len(ex.points), cfg.seed_tries)
        candidates = np.atleast_1d(ex.tree.query(np.asarray(seed_point), k=k)[1])
    start = None
    for i in candidates:
        found = ex.seed(ex.points[i])
        if found is not None and (start is None or found.slabs > start.slabs):
            start = found
        if start is not None and start.slabs == cfg.slabs:
            break  # every slab: not at a gap or an end
    if start is None:
        raise NotATubeError(
            f"no tube cross-section of radius about {radius_guess:g} found near the seed"
        )
    fwd, r_fwd = ex.march(start, 1.0)
    bwd, r_bwd = ex.march(start, -1.0)
    xyz = np.array([*bwd[::-1], start.centre, *fwd])
    if len(xyz) < 3:
        raise NotATubeError("the tube could not be followed beyond its seed")
    r_march = float(np.median([*r_bwd, *r_fwd, start.radius]))
    radius, mad, inliers = _radius(ex.points[: cfg.radius_points], xyz, r_march)
    if inliers < cfg.min_surface_inliers:
        raise NotATubeError(
            f"only {100 * inliers:.0f} % of the points lie on a tube around the traced axis "
            f"(radius {radius:.4g}, spread {mad:.3g})"
        )
    return Axis(xyz=xyz, radius=radius, radius_mad=mad, inlier_fraction=inliers)


def _radius(points: np.ndarray, axis_xyz: np.ndarray, r_guess: float) -> tuple[float, float, float]:
    """Median and scaled MAD of the point-to-axis distances near ``r_guess``; inlier share."""
    _, dense = resample(axis_xyz, 0.1 * r_guess)
    line = Polyline(dense)
    near = line.closest(points)
    d = near.distance
    # Points whose foot is an axis end may lie beyond the tube end: exclude them.
    inner = (near.s > 0) & (near.s < line.length)
    band = inner & (np.abs(d - r_guess) < 0.3 * r_guess)
    if not band.any():
        return r_guess, float("nan"), 0.0
    radius = float(np.median(d[band]))
    mad = float(_MAD_TO_SIGMA * np.median(np.abs(d[band] - radius)))
    inliers = float(np.mean(np.abs(d - radius) < max(3.0 * mad, 1e-3 * radius)))
    return radius, mad, inliers
