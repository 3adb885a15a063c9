"""The observation o_t = [o_c, o_f] of Eq. (21)-(22), scaled to order one.

Layout of one row (K ray directions, obs_dim = 17 + K; K = 26 by default):

======================  ==========================================  ==============
slice                   quantity                                    scaling
======================  ==========================================  ==============
``[0:3]``               position r(s_t) = (x, y, z), Eq. (21)       (r - c) / h
``[3:3+K]``             ray distances d_t to obstacles, Eq. (21)    d / ray_range
``[3+K]``               kappa_t, Eq. (22)                           kappa / kappa_hi
``[4+K]``               tau_t, Eq. (22)                             tau / max|tau|
``[5+K:8+K]``           tangent T(s_t)                              unit vector
``[8+K:11+K]``          normal N(s_t)                               unit vector
``[11+K:14+K]``         T_tar - T(s_t)                              as is, in [-2, 2]
``[14+K:17+K]``         r_tar - r(s_t)                              / obs_dist_scale
======================  ==========================================  ==============

c and h are the centre and half extent of the scene bounds (so inside the bounds the
position lies in [-1, 1]); ray distances are capped at the ray range (so in [0, 1]);
kappa_hi and max|tau| are the ends of the scene's Eq. (20) ranges.

With ``EnvConfig.goal_frame = "local"`` the last two blocks are expressed in the pipe's
own frame (T, N, B): ``tangent_error`` holds T_tar in (T, N, B) and ``offset`` holds
r_tar - r in (T, N, B) / obs_dist_scale, and a third block ``approach`` (3 values,
obs_dim = 20 + K) holds r_app - r in (T, N, B) / obs_dist_scale, r_app the approach point
of the fpro reward preset. The curvature and torsion act in that frame (Eq. 12), so the
goal is seen the way an action moves it.

With a guide centre line (``EnvConfig.guide_points`` > 0 and ``reward.guide = route``) a
last block ``guide`` holds J look-ahead points of the guide (at R_min/4, R_min/2, R_min,
... past the pipe's projection on it) as q - r in (T, N, B) over the look-ahead distance,
clipped to +-4.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

FEATURES = ("position", "rays", "kappa", "tau", "tangent", "normal", "tangent_error", "offset")
#: The extra block of the local goal frame.
LOCAL_FEATURES = (*FEATURES, "approach")


@dataclass(frozen=True)
class ObservationLayout:
    """Where each quantity of Eq. (21)-(22) sits in an observation row; ``guide`` > 0
    appends a ``guide`` block of that many look-ahead points (3 values each)."""

    n_rays: int
    local: bool = False
    guide: int = 0

    @property
    def base_dim(self) -> int:
        """Length of a row without the guide block."""
        return (20 if self.local else 17) + self.n_rays

    @property
    def dim(self) -> int:
        """Length of one observation row."""
        return self.base_dim + 3 * self.guide

    def slices(self) -> dict[str, slice]:
        """Slice of each feature, keyed by the names in ``FEATURES`` (``LOCAL_FEATURES``)
        and ``guide``."""
        k = self.n_rays
        names = LOCAL_FEATURES if self.local else FEATURES
        widths = (3, k, 1, 1, 3, 3, 3, 3, 3)[: len(names)]
        out, start = {}, 0
        for name, width in zip(names, widths, strict=True):
            out[name] = slice(start, start + width)
            start += width
        if self.guide:
            out["guide"] = slice(start, start + 3 * self.guide)
        return out


@dataclass(frozen=True)
class ObservationScale:
    """Constants of the scaling above, from the scene bounds, limits and EnvConfig."""

    centre: np.ndarray  # (3,) mm
    inv_half_extent: np.ndarray  # (3,) 1/mm
    inv_ray_range: float
    inv_kappa: float
    inv_tau: float
    inv_dist: float
    approach: np.ndarray  # (3,) r_app, mm (the local frame's third goal block)

    @classmethod
    def build(
        cls,
        bounds: tuple[np.ndarray, np.ndarray],
        kappa_range: tuple[float, float],
        tau_range: tuple[float, float],
        ray_range_mm: float,
        dist_scale_mm: float,
        approach: np.ndarray | None = None,
    ) -> ObservationScale:
        lo, hi = (np.asarray(b, float) for b in bounds)
        tau_abs = max(abs(tau_range[0]), abs(tau_range[1]))
        return cls(
            centre=0.5 * (lo + hi),
            inv_half_extent=2.0 / (hi - lo),
            inv_ray_range=1.0 / ray_range_mm,
            inv_kappa=1.0 / kappa_range[1],
            inv_tau=1.0 / tau_abs if tau_abs > 0 else 0.0,
            inv_dist=1.0 / dist_scale_mm,
            approach=np.zeros(3) if approach is None else np.asarray(approach, float),
        )


def observation_bounds(
    layout: ObservationLayout,
    scale: ObservationScale,
    bounds: tuple[np.ndarray, np.ndarray],
    r_tar: np.ndarray,
    s_max_mm: float,
    margin: float = 1e-3,
) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) float32 of every feature. A row's position lies within ``s_max`` of the
    bounds (a segment starts inside them), which bounds the position and offset features;
    ``margin`` covers float32 rounding."""
    sl = layout.slices()
    lo, hi = (np.asarray(b, float) for b in bounds)
    low = np.empty(layout.dim)
    high = np.empty(layout.dim)
    reach_lo, reach_hi = lo - s_max_mm, hi + s_max_mm
    low[sl["position"]] = (reach_lo - scale.centre) * scale.inv_half_extent
    high[sl["position"]] = (reach_hi - scale.centre) * scale.inv_half_extent
    low[sl["rays"]], high[sl["rays"]] = 0.0, 1.0
    low[sl["kappa"]], high[sl["kappa"]] = 0.0, 1.0
    low[sl["tau"]], high[sl["tau"]] = -1.0, 1.0
    for name in ("tangent", "normal"):
        low[sl[name]], high[sl[name]] = -1.0, 1.0
    if layout.guide:
        low[sl["guide"]], high[sl["guide"]] = -GUIDE_CLIP, GUIDE_CLIP
    if layout.local:  # frame components of bounded vectors
        low[sl["tangent_error"]], high[sl["tangent_error"]] = -1.0, 1.0
        for name, point in (("offset", np.asarray(r_tar)), ("approach", scale.approach)):
            reach = np.max(np.linalg.norm(_corners(reach_lo, reach_hi) - point, axis=1))
            low[sl[name]], high[sl[name]] = -reach * scale.inv_dist, reach * scale.inv_dist
    else:
        low[sl["tangent_error"]], high[sl["tangent_error"]] = -2.0, 2.0
        low[sl["offset"]] = (np.asarray(r_tar) - reach_hi) * scale.inv_dist
        high[sl["offset"]] = (np.asarray(r_tar) - reach_lo) * scale.inv_dist
    return (low - margin).astype(np.float32), (high + margin).astype(np.float32)


def _corners(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The 8 corners (8, 3) of the box [lo, hi]."""
    return np.array([[(lo, hi)[(c >> a) & 1][a] for a in range(3)] for c in range(8)])


def build_observation(
    position: np.ndarray,
    frame: np.ndarray,
    kappa: np.ndarray,
    tau: np.ndarray,
    rays: np.ndarray,
    r_tar: np.ndarray,
    t_tar: np.ndarray,
    scale: ObservationScale,
    out: np.ndarray | None = None,
    local: bool = False,
) -> np.ndarray:
    """Observation rows (B, 17 + K) float32 from the state (frame rows are T, N, B);
    (B, 20 + K) in the local goal frame (``local``)."""
    b, k = rays.shape
    if out is None:
        out = np.empty((b, (20 if local else 17) + k), np.float32)
    elif out.shape[1] < (20 if local else 17) + k:
        raise ValueError(f"observation rows of {out.shape[1]} values are too short")
    _fill(
        position, frame, kappa, tau, rays, r_tar, t_tar, scale.centre, scale.inv_half_extent,
        scale.inv_ray_range, scale.inv_kappa, scale.inv_tau, scale.inv_dist, out,
    )  # fmt: skip
    if local:
        _fill_local(position, frame, r_tar, t_tar, scale.approach, scale.inv_dist, k, out)
    return out


#: Guide look-ahead components are clipped to this many look-ahead distances.
GUIDE_CLIP = 4.0


@njit(cache=True)
def fill_guide(
    position: np.ndarray, frame: np.ndarray, points: np.ndarray, ahead: np.ndarray,
    start: int, out: np.ndarray,
) -> None:  # fmt: skip
    """Write the guide block: look-ahead point j of row i (``points`` (B, J, 3), world)
    as q - r in the pipe's (T, N, B) frame over its look-ahead distance ``ahead[j]``,
    clipped to +-GUIDE_CLIP, from column ``start`` on."""
    for i in range(position.shape[0]):
        for j in range(points.shape[1]):
            for r in range(3):
                v = 0.0
                for a in range(3):
                    v += (points[i, j, a] - position[i, a]) * frame[i, r, a]
                v /= ahead[j]
                out[i, start + 3 * j + r] = min(max(v, -GUIDE_CLIP), GUIDE_CLIP)


@njit(cache=True)
def _fill(
    pos: np.ndarray,
    frame: np.ndarray,
    kappa: np.ndarray,
    tau: np.ndarray,
    rays: np.ndarray,
    r_tar: np.ndarray,
    t_tar: np.ndarray,
    centre: np.ndarray,
    inv_half: np.ndarray,
    inv_ray: float,
    inv_kappa: float,
    inv_tau: float,
    inv_dist: float,
    out: np.ndarray,
) -> None:
    b, k = rays.shape
    for i in range(b):
        for a in range(3):
            out[i, a] = (pos[i, a] - centre[a]) * inv_half[a]
        for j in range(k):
            out[i, 3 + j] = min(rays[i, j] * inv_ray, 1.0)
        out[i, 3 + k] = kappa[i] * inv_kappa
        out[i, 4 + k] = tau[i] * inv_tau
        for a in range(3):
            out[i, 5 + k + a] = frame[i, 0, a]
            out[i, 8 + k + a] = frame[i, 1, a]
            out[i, 11 + k + a] = t_tar[a] - frame[i, 0, a]
            out[i, 14 + k + a] = (r_tar[a] - pos[i, a]) * inv_dist


@njit(cache=True)
def _fill_local(
    pos: np.ndarray,
    frame: np.ndarray,
    r_tar: np.ndarray,
    t_tar: np.ndarray,
    approach: np.ndarray,
    inv_dist: float,
    k: int,
    out: np.ndarray,
) -> None:
    """Overwrite the goal blocks with their (T, N, B) components and add ``approach``."""
    for i in range(pos.shape[0]):
        for r in range(3):  # r-th frame axis
            tt = 0.0
            off = 0.0
            app = 0.0
            for a in range(3):
                e = frame[i, r, a]
                tt += t_tar[a] * e
                off += (r_tar[a] - pos[i, a]) * e
                app += (approach[a] - pos[i, a]) * e
            out[i, 11 + k + r] = tt
            out[i, 14 + k + r] = off * inv_dist
            out[i, 17 + k + r] = app * inv_dist
