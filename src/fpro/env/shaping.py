"""The ``fpro`` reward preset: potential-based shaping towards an aligned port entry.

The paper's stage-guided reward (Eq. 25-36, ``fpro.env.reward``) pays an undiscounted
difference of l_align from the step after entering the alignment ball, so a worse entry
earns more; its r_dist pulls the pipe at the port point itself, from any side
(docs/environment.md, "Reward presets"). This preset keeps the paper's stages and
terms for the bookkeeping and replaces the guidance by a potential (Ng et al., 1999):

    F(s, s') = gamma Phi(s') - Phi(s),
    Phi(s)   = -w_goal |g - r| - w_entry R_min (angle(T, u) + angle(u, T_tar))   [per mm]

an estimate of the pipe still to bend, in mm (a Dubins-like cost to go):

- g: the closest point to r of the approach segment [r_app, r_tar], where the approach
  point r_app = r_tar - setback T_tar lies behind the port (setback = R_min by default),
  so the pipe is drawn to arrive from the right side;
- u = (g - r) + R_min T_tar: the heading to take, towards g and turned along T_tar
  within about R_min of it (u = T_tar on the segment);
- R_min (angle(T, u) + angle(u, T_tar)): the arc length of the two turns, first onto
  u and then onto T_tar, at the tightest radius (FPRO-R, ``stage_bonus = False``, drops
  them). On the approach segment and aligned, Phi = 0.

With a guide route (``RewardConfig.guide = "route"``: a collision-free, manufacturable
reference pipe, the closed search route of ``fpro.search.reference_route``) the potential
is the route still to go along the guide instead:

    Phi(s) = -w_goal ((L - sigma) + lateral d) - w_entry R_min angle(T, q - r)

- sigma: arc length of the closest guide point, searched in a window around the last
  one (so a pipe beside a wall is not projected onto the guide beyond it); d: the
  distance to it, weighted by ``guide_lateral``; L: the guide's length;
- q: the guide point ``guide_lookahead_mm`` (R_min/2) further on, past the port straight
  along T_tar: the heading term points the pipe back onto the guide and, at its end,
  along T_tar (a pure-pursuit heading). At the port, aligned, Phi = 0.

This potential knows the way round the obstacles and the side the port is entered from,
which the approach-segment potential does not (docs/training.md). The observation shows
the guide's look-ahead points in the pipe's frame (``fpro.env.observation``).

``shaping_gamma`` defaults to 1: the undiscounted difference keeps the optimum of the
undiscounted task (shortest successful pipe) and, unlike gamma < 1 with a negative
potential, pays no living bonus (1 - gamma) |Phi| far from the port, which measured
as routes that wander (docs/training.md).

Base rewards: -w_len per mm of pipe (Eq. 29), -w_obs and -w_manuf per colliding and
violating fraction (Eq. 30-31), r_success once on a successful route and r_fail once on a
failure (charged by the core). Because F is potential-based its discounted sum over an
episode is gamma^T Phi(s_T) - Phi(s_0): it cannot reward a loop and, with the last state
a port entry, it does not change which successful route is best.

A route completes when l_align < eps_final (Eq. 32), the end tangent is within
eps_angle_deg of T_tar and the port lies ahead; the core then checks the straight
lead-out (``fpro.env.core``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from fpro.env.config import RewardConfig
from fpro.env.reward import (
    ALIGNMENT,
    NAVIGATION,
    SHOOTING,
    _angle,
    _l_align,
    sample_counts,
)

# Layout of the parameter vector the kernel reads (built by ``shaping_params``).
_W_GOAL, _W_ENTRY, _W_LEN, _W_OBS, _W_MANUF = 0, 1, 2, 3, 4
_USE_ENTRY, _SETBACK, _GAMMA, _EPS_ALIGN, _EPS_SHOOT = 5, 6, 7, 8, 9
_EPS_FINAL, _EPS_ANGLE, _S_MAX, _R_MIN, _LOOKAHEAD, _W_LATERAL = 10, 11, 12, 13, 14, 15
_N_PARAMS = 16
#: The guide projection looks this many s_max back and ahead of the last projection.
_WINDOW_BACK, _WINDOW_AHEAD = 1.0, 3.0


def setback_mm(cfg: RewardConfig, r_min_mm: float) -> float:
    """Distance of the approach point behind the target port (default R_min)."""
    return r_min_mm if cfg.setback_mm is None else float(cfg.setback_mm)


def shaping_params(cfg: RewardConfig, s_max_mm: float, r_min_mm: float) -> np.ndarray:
    """Pack ``cfg`` with s_max (Eq. 34) and R_min (Eq. 11) for ``shaped_reward``."""
    p = np.empty(_N_PARAMS)
    p[_W_GOAL], p[_W_ENTRY], p[_W_LEN] = cfg.w_goal, cfg.w_entry, cfg.w_len
    p[_W_OBS], p[_W_MANUF] = cfg.w_obs, cfg.w_manuf
    p[_USE_ENTRY] = 1.0 if cfg.stage_bonus else 0.0
    p[_SETBACK], p[_GAMMA] = setback_mm(cfg, r_min_mm), cfg.shaping_gamma
    p[_EPS_ALIGN], p[_EPS_SHOOT], p[_EPS_FINAL] = cfg.eps_align_mm, cfg.eps_shoot, cfg.eps_final
    p[_EPS_ANGLE] = math.radians(cfg.eps_angle_deg)
    p[_S_MAX], p[_R_MIN] = s_max_mm, r_min_mm
    p[_LOOKAHEAD] = guide_lookahead_mm(cfg, r_min_mm)
    p[_W_LATERAL] = cfg.guide_lateral
    return p


def guide_lookahead_mm(cfg: RewardConfig, r_min_mm: float) -> float:
    """How far ahead along the guide the heading target lies (default R_min / 2)."""
    return 0.5 * r_min_mm if cfg.guide_lookahead_mm is None else float(cfg.guide_lookahead_mm)


def guide_array(points: np.ndarray) -> np.ndarray:
    """A guide centre line (M, 3) as the (M, 4) rows x, y, z, arc length the kernels read;
    repeated points are dropped."""
    pts = np.asarray(points, float)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-9])
    pts = pts[keep]
    if len(pts) < 2:
        raise ValueError("a guide needs at least two distinct points")
    sigma = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    return np.column_stack([pts, sigma])


@njit(cache=True)
def _potential(
    px: float, py: float, pz: float, tx: float, ty: float, tz: float,
    r_tar: np.ndarray, t_tar: np.ndarray, p: np.ndarray,
) -> float:  # fmt: skip
    """Phi of one state (module docstring); t_tar is a unit vector."""
    ox, oy, oz = px - r_tar[0], py - r_tar[1], pz - r_tar[2]
    # g: the closest point of the approach segment r_tar + along T_tar, along in [-setback, 0]
    along = ox * t_tar[0] + oy * t_tar[1] + oz * t_tar[2]
    clamp = min(max(along, -p[_SETBACK]), 0.0)
    dx = r_tar[0] + clamp * t_tar[0] - px
    dy = r_tar[1] + clamp * t_tar[1] - py
    dz = r_tar[2] + clamp * t_tar[2] - pz
    d_goal = math.sqrt(dx * dx + dy * dy + dz * dz)
    phi = -p[_W_GOAL] * d_goal
    if p[_USE_ENTRY] != 0.0:
        # heading u: towards g, turned along T_tar within R_min of it (u = T_tar at g)
        rho = p[_R_MIN]
        ux, uy, uz = dx + rho * t_tar[0], dy + rho * t_tar[1], dz + rho * t_tar[2]
        turn = _angle(tx, ty, tz, ux, uy, uz)
        turn += _angle(ux, uy, uz, t_tar[0], t_tar[1], t_tar[2])
        phi -= p[_W_ENTRY] * rho * turn
    return phi


@njit(cache=True)
def potentials(
    position: np.ndarray, tangent: np.ndarray, r_tar: np.ndarray, t_tar: np.ndarray,
    p: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """Phi (B,) of states given as positions and tangents (B, 3)."""
    b = position.shape[0]
    out = np.empty(b)
    for i in range(b):
        out[i] = _potential(position[i, 0], position[i, 1], position[i, 2],
                            tangent[i, 0], tangent[i, 1], tangent[i, 2], r_tar, t_tar, p)
    return out


@njit(cache=True)
def guide_points(sigma: np.ndarray, ahead: np.ndarray, guide: np.ndarray, t_tar: np.ndarray
                 ) -> np.ndarray:  # fmt: skip
    """The guide's points (B, J, 3) at arc lengths sigma + ahead[j] (past the port:
    straight along T_tar)."""
    out = np.empty((sigma.shape[0], ahead.shape[0], 3))
    for i in range(sigma.shape[0]):
        for j in range(ahead.shape[0]):
            x, y, z = _guide_point(guide, sigma[i] + ahead[j], t_tar)
            out[i, j, 0], out[i, j, 1], out[i, j, 2] = x, y, z
    return out


@njit(cache=True)
def _guide_point(guide: np.ndarray, sigma: float, t_tar: np.ndarray) -> tuple[float, float, float]:
    """The guide's point at arc length ``sigma``, continued straight along T_tar past its
    end (the port)."""
    m = guide.shape[0]
    total = guide[m - 1, 3]
    if sigma >= total:
        extra = sigma - total
        return (guide[m - 1, 0] + extra * t_tar[0], guide[m - 1, 1] + extra * t_tar[1],
                guide[m - 1, 2] + extra * t_tar[2])  # fmt: skip
    k = min(max(np.searchsorted(guide[:, 3], sigma) - 1, 0), m - 2)
    w = (sigma - guide[k, 3]) / (guide[k + 1, 3] - guide[k, 3])
    return (guide[k, 0] + w * (guide[k + 1, 0] - guide[k, 0]),
            guide[k, 1] + w * (guide[k + 1, 1] - guide[k, 1]),
            guide[k, 2] + w * (guide[k + 1, 2] - guide[k, 2]))  # fmt: skip


@njit(cache=True)
def guide_potentials(
    position: np.ndarray, tangent: np.ndarray, sigma_prev: np.ndarray, guide: np.ndarray,
    t_tar: np.ndarray, p: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """(Phi (B,), sigma (B,)) of the guide potential (module docstring): sigma is the arc
    length of the closest guide point, searched from ``sigma_prev`` - s_max to
    ``sigma_prev`` + 3 s_max (the pipe advances at most s_max a step, and a window keeps a
    pipe beside a wall from being projected onto the guide's far side of it)."""
    b, m = position.shape[0], guide.shape[0]
    total = guide[m - 1, 3]
    phi = np.empty(b)
    sigma = np.empty(b)
    for i in range(b):
        px, py, pz = position[i, 0], position[i, 1], position[i, 2]
        lo = sigma_prev[i] - _WINDOW_BACK * p[_S_MAX]
        hi = sigma_prev[i] + _WINDOW_AHEAD * p[_S_MAX]
        k0 = min(max(np.searchsorted(guide[:, 3], lo) - 1, 0), m - 2)
        k1 = min(max(np.searchsorted(guide[:, 3], hi), k0 + 1), m - 1)
        best, best_sigma = math.inf, 0.0
        for k in range(k0, k1):
            ex, ey, ez = guide[k + 1, 0] - guide[k, 0], guide[k + 1, 1] - guide[k, 1], \
                guide[k + 1, 2] - guide[k, 2]
            seg = guide[k + 1, 3] - guide[k, 3]
            w = ((px - guide[k, 0]) * ex + (py - guide[k, 1]) * ey + (pz - guide[k, 2]) * ez)
            w = min(max(w / (seg * seg), 0.0), 1.0)
            dx = guide[k, 0] + w * ex - px
            dy = guide[k, 1] + w * ey - py
            dz = guide[k, 2] + w * ez - pz
            d = math.sqrt(dx * dx + dy * dy + dz * dz)
            if d < best:
                best, best_sigma = d, guide[k, 3] + w * seg
        qx, qy, qz = _guide_point(guide, best_sigma + p[_LOOKAHEAD], t_tar)
        value = -p[_W_GOAL] * (total - best_sigma + p[_W_LATERAL] * best)
        if p[_USE_ENTRY] != 0.0:
            turn = _angle(tangent[i, 0], tangent[i, 1], tangent[i, 2], qx - px, qy - py, qz - pz)
            value -= p[_W_ENTRY] * p[_R_MIN] * turn
        phi[i] = value
        sigma[i] = best_sigma
    return phi, sigma


@njit(cache=True)
def shaped_reward(
    phi_old: np.ndarray,
    phi_new: np.ndarray,
    pos_new: np.ndarray,
    tan_new: np.ndarray,
    ds: np.ndarray,
    collide: np.ndarray,
    kappa: np.ndarray,
    tau: np.ndarray,
    stage: np.ndarray,
    r_tar: np.ndarray,
    t_tar: np.ndarray,
    p: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Score one new segment per row with the fpro preset, given the potentials of the
    states before and after it (``potentials`` or ``guide_potentials``); the returns of
    ``fpro.env.reward.segment_reward`` (``terms``: r_dist holds gamma Phi' - Phi in reward
    units, r_angle 0, r_len in mm, r_obs and r_manuf as fractions, r_bonus 0 (the success
    bonus is paid with the lead-out) and r_align 0)."""
    b, n = collide.shape
    reward = np.empty(b)
    terms = np.zeros((b, 7))
    new_stage = np.empty(b, np.int8)
    l_new_out = np.empty(b)
    n_coll = np.empty(b, np.int64)
    n_manuf = np.empty(b, np.int64)
    complete = np.zeros(b, np.bool_)
    t_norm = math.sqrt(t_tar[0] ** 2 + t_tar[1] ** 2 + t_tar[2] ** 2)
    s_max, r_min, gamma = p[_S_MAX], p[_R_MIN], p[_GAMMA]
    for i in range(b):
        shaping = gamma * phi_new[i] - phi_old[i]
        c, m = sample_counts(collide[i], kappa[i], tau[i], r_min)  # Eq. (30)-(31)
        r_obs = -c / n
        r_manuf = -m / n
        reward[i] = shaping - p[_W_LEN] * ds[i] + p[_W_OBS] * r_obs + p[_W_MANUF] * r_manuf
        # The paper's stages, kept for the statistics (no bonus in this preset).
        d_new = math.sqrt((pos_new[i, 0] - r_tar[0]) ** 2 + (pos_new[i, 1] - r_tar[1]) ** 2
                          + (pos_new[i, 2] - r_tar[2]) ** 2)
        l_new = _l_align(
            pos_new[i, 0], pos_new[i, 1], pos_new[i, 2],
            tan_new[i, 0], tan_new[i, 1], tan_new[i, 2], r_tar, t_tar, t_norm, s_max,
        )  # fmt: skip
        st = max(stage[i], NAVIGATION)
        if st < ALIGNMENT and d_new < p[_EPS_ALIGN]:
            st = ALIGNMENT
        if st == ALIGNMENT and l_new < p[_EPS_SHOOT]:
            st = SHOOTING
        ang = _angle(tan_new[i, 0], tan_new[i, 1], tan_new[i, 2], t_tar[0], t_tar[1], t_tar[2])
        if l_new < p[_EPS_FINAL] and ang <= p[_EPS_ANGLE]:
            ahead = (
                (r_tar[0] - pos_new[i, 0]) * tan_new[i, 0]
                + (r_tar[1] - pos_new[i, 1]) * tan_new[i, 1]
                + (r_tar[2] - pos_new[i, 2]) * tan_new[i, 2]
            )
            complete[i] = ahead >= 0.0
            if complete[i]:
                st = SHOOTING
        terms[i, 0], terms[i, 2] = shaping, -ds[i]
        terms[i, 3], terms[i, 4] = r_obs, r_manuf
        new_stage[i] = st
        l_new_out[i] = l_new
        n_coll[i] = c
        n_manuf[i] = m
    return reward, terms, new_stage, l_new_out, n_coll, n_manuf, complete
