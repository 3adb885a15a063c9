"""The stage-guided reward of Section 3.3.3, Eq. (25)-(36), vectorised over the batch.

``segment_reward`` is the hot-path kernel (numba, one compiled loop over the batch):
it scores one new Hermite segment per row with the objective reward r_o (Eq. 26-31)
and the stage bonus r_s (Eq. 35-36; Eq. 35 restored in docs/equations.md) and advances the stage
machine startup -> navigation -> alignment -> shooting -> success. The numpy helpers
(``angle_between``, ``alignment_loss``, ``manuf_violation``) state the same equations
for one-off use (metrics, tests, the lead-out).

Units: r_dist and r_len in mm, r_angle in degrees, r_obs and r_manuf as fractions of
the segment's N sample points (Eq. 30-31); see fpro.env.config for the weights.

Stage rules (documented choices where the paper is silent):
- the first action (t = 0) ends the startup stage: the row is in navigation after it;
- alignment starts when ||r - r_tar|| < eps_align (bonus r_bonus once); shooting when,
  in alignment, l_align < eps_shoot (bonus once more); both may happen in one step;
- the stage never goes back, so each bonus is paid at most once per episode;
- the w_align / w_shoot shaping of a step uses the stage the step *started* in, so the
  step that enters a stage earns its bonus but no shaping from the far side of the
  threshold;
- completion needs the shooting stage, l_align < eps_final and the target port ahead
  of the end tangent (a straight lead-out of positive length reaches it).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from fpro.env.config import RewardConfig
from fpro.manufacturing.feasible import eq11_ok, in_disk_kernel

STARTUP, NAVIGATION, ALIGNMENT, SHOOTING, SUCCESS = 0, 1, 2, 3, 4
STAGE_NAMES = ("startup", "navigation", "alignment", "shooting", "success")

#: Columns of the per-row reward terms returned by ``segment_reward`` (unweighted).
TERMS = ("r_dist", "r_angle", "r_len", "r_obs", "r_manuf", "r_bonus", "r_align")

# Layout of the parameter vector the kernel reads (built by ``reward_params``).
_W_DIST, _W_ANGLE, _W_LEN, _W_OBS, _W_MANUF = 0, 1, 2, 3, 4
_STAGE_BONUS, _R_BONUS, _W_ALIGN, _W_SHOOT = 5, 6, 7, 8
_EPS_ALIGN, _EPS_SHOOT, _EPS_FINAL, _S_MAX, _R_MIN = 9, 10, 11, 12, 13
_ALIGN_CAP = 14
_N_PARAMS = 15


def reward_params(cfg: RewardConfig, s_max_mm: float, r_min_mm: float) -> np.ndarray:
    """Pack ``cfg`` with s_max (Eq. 34) and R_min (Eq. 11) for ``segment_reward``."""
    p = np.empty(_N_PARAMS)
    p[_W_DIST], p[_W_ANGLE], p[_W_LEN] = cfg.w_dist, cfg.w_angle, cfg.w_len
    p[_W_OBS], p[_W_MANUF] = cfg.w_obs, cfg.w_manuf
    p[_STAGE_BONUS] = 1.0 if cfg.stage_bonus else 0.0
    p[_R_BONUS], p[_W_ALIGN], p[_W_SHOOT] = cfg.r_bonus, cfg.w_align, cfg.w_shoot
    p[_EPS_ALIGN], p[_EPS_SHOOT], p[_EPS_FINAL] = cfg.eps_align_mm, cfg.eps_shoot, cfg.eps_final
    p[_S_MAX], p[_R_MIN] = s_max_mm, r_min_mm
    p[_ALIGN_CAP] = math.inf if cfg.align_cap is None else cfg.align_cap
    return p


def cross3(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``np.cross`` of 3-vectors along the last axis, the same products in the same order
    (bit-identical), written out because np.cross's axis handling made it 1.7x slower on
    the (B, 3) arrays of every environment step."""
    out = np.empty(np.broadcast_shapes(u.shape, v.shape))
    out[..., 0] = u[..., 1] * v[..., 2] - u[..., 2] * v[..., 1]
    out[..., 1] = u[..., 2] * v[..., 0] - u[..., 0] * v[..., 2]
    out[..., 2] = u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
    return out


def angle_between(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Angle between vectors along the last axis, radians (atan2 form, exact near 0 and pi)."""
    u, v = np.asarray(u, float), np.asarray(v, float)
    return np.arctan2(np.linalg.norm(cross3(u, v), axis=-1), np.sum(u * v, axis=-1))


def alignment_loss(
    position: np.ndarray,
    tangent: np.ndarray,
    r_tar: np.ndarray,
    t_tar: np.ndarray,
    s_max_mm: float,
) -> np.ndarray:
    """l_align = (l_angle + l_dist) / 2, Eq. (32)-(34), along the last axis.

    l_angle is the tangent's angle to T_tar over pi (Eq. 33); l_dist the distance from the
    end to the target line (r_tar, T_tar) over s_max (Eq. 34).
    """
    t_tar = np.asarray(t_tar, float)
    l_angle = angle_between(tangent, t_tar) / math.pi
    offset = np.asarray(position, float) - np.asarray(r_tar, float)
    lateral = np.linalg.norm(cross3(offset, t_tar), axis=-1) / np.linalg.norm(t_tar, axis=-1)
    return 0.5 * (l_angle + lateral / s_max_mm)


def manuf_violation(kappa: np.ndarray, tau: np.ndarray, r_min_mm: float) -> np.ndarray:
    """Indicator of Eq. (31): R0 = kappa/(kappa^2+tau^2) < R_min (Eq. 7, 11).

    Tested without division (``eq11_ok``), so a straight point (kappa = tau = 0) does not
    violate and kappa = 0, tau != 0 (R0 = 0) does (docs/equations.md, Eq. 7). The die-size bound is
    implied whenever k*A0 <= R_min (the defaults: 60 mm <= 100 mm).
    """
    return ~eq11_ok(kappa, tau, r_min_mm)


@njit(cache=True, inline="always")
def _angle(ax: float, ay: float, az: float, bx: float, by: float, bz: float) -> float:
    cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    return math.atan2(math.sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz)


@njit(cache=True, inline="always")
def _l_align(
    px: float, py: float, pz: float, tx: float, ty: float, tz: float,
    r_tar: np.ndarray, t_tar: np.ndarray, t_norm: float, s_max: float,
) -> float:  # fmt: skip
    """Eq. (32)-(34) for one row."""
    l_angle = _angle(tx, ty, tz, t_tar[0], t_tar[1], t_tar[2]) / math.pi
    ox, oy, oz = px - r_tar[0], py - r_tar[1], pz - r_tar[2]
    cx = oy * t_tar[2] - oz * t_tar[1]
    cy = oz * t_tar[0] - ox * t_tar[2]
    cz = ox * t_tar[1] - oy * t_tar[0]
    l_dist = math.sqrt(cx * cx + cy * cy + cz * cz) / (t_norm * s_max)
    return 0.5 * (l_angle + l_dist)


@njit(cache=True, inline="always")
def sample_counts(
    collide: np.ndarray, kappa: np.ndarray, tau: np.ndarray, r_min: float
) -> tuple[int, int]:
    """(colliding, Eq. 11-violating) counts of one segment's N sample points."""
    c = 0
    m = 0
    for j in range(collide.shape[0]):
        if collide[j]:
            c += 1
        if not in_disk_kernel(kappa[j], tau[j], r_min):  # Eq. 11, kappa >= 0 here
            m += 1
    return c, m


@njit(cache=True)
def segment_reward(
    pos_old: np.ndarray,
    tan_old: np.ndarray,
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
    """Score one new segment per row: r_t = r_o + r_s, Eq. (25)-(36).

    Shapes: positions and tangents (B, 3); ``ds`` (B,) segment length; ``collide`` (B, N)
    obstacle indicator of the N new sample points (Eq. 30); ``kappa``, ``tau`` (B, N)
    profile at those points (Eq. 31); ``stage`` (B,) stage before the step; ``p`` from
    ``reward_params``.

    Returns ``(reward (B,), terms (B, 7), stage (B,), l_align (B,), n_collide (B,),
    n_manuf (B,), complete (B,) bool)``; ``terms`` holds the unweighted r_dist (mm),
    r_angle (deg), r_len (mm), r_obs, r_manuf and the paid r_bonus and weighted r_align.
    ``complete`` marks rows that met the completion test (see the module docstring); the
    caller still checks the lead-out before declaring success.
    """
    b, n = collide.shape
    reward = np.empty(b)
    terms = np.zeros((b, 7))
    new_stage = np.empty(b, np.int8)
    l_new_out = np.empty(b)
    n_coll = np.empty(b, np.int64)
    n_manuf = np.empty(b, np.int64)
    complete = np.zeros(b, np.bool_)
    t_norm = math.sqrt(t_tar[0] ** 2 + t_tar[1] ** 2 + t_tar[2] ** 2)
    s_max, r_min = p[_S_MAX], p[_R_MIN]
    use_stage = p[_STAGE_BONUS] != 0.0
    for i in range(b):
        # Eq. (27): r_dist = ||r(s_t) - r_tar|| - ||r(s_t+1) - r_tar||
        d_old = math.sqrt(
            (pos_old[i, 0] - r_tar[0]) ** 2
            + (pos_old[i, 1] - r_tar[1]) ** 2
            + (pos_old[i, 2] - r_tar[2]) ** 2
        )
        d_new = math.sqrt(
            (pos_new[i, 0] - r_tar[0]) ** 2
            + (pos_new[i, 1] - r_tar[1]) ** 2
            + (pos_new[i, 2] - r_tar[2]) ** 2
        )
        r_dist = d_old - d_new
        # Eq. (28) in degrees
        a_old = _angle(tan_old[i, 0], tan_old[i, 1], tan_old[i, 2], t_tar[0], t_tar[1], t_tar[2])
        a_new = _angle(tan_new[i, 0], tan_new[i, 1], tan_new[i, 2], t_tar[0], t_tar[1], t_tar[2])
        r_angle = math.degrees(a_old - a_new)
        # Eq. (29)
        r_len = -ds[i]
        # Eq. (30)-(31): fractions of the N sample points
        c, m = sample_counts(collide[i], kappa[i], tau[i], r_min)  # Eq. (30)-(31)
        r_obs = -c / n
        r_manuf = -m / n
        r_o = (
            p[_W_DIST] * r_dist
            + p[_W_ANGLE] * r_angle
            + p[_W_LEN] * r_len
            + p[_W_OBS] * r_obs
            + p[_W_MANUF] * r_manuf
        )
        # Stage machine and bonus, Eq. (32)-(36)
        st_old = stage[i]
        l_old = _l_align(
            pos_old[i, 0], pos_old[i, 1], pos_old[i, 2],
            tan_old[i, 0], tan_old[i, 1], tan_old[i, 2], r_tar, t_tar, t_norm, s_max,
        )  # fmt: skip
        l_new = _l_align(
            pos_new[i, 0], pos_new[i, 1], pos_new[i, 2],
            tan_new[i, 0], tan_new[i, 1], tan_new[i, 2], r_tar, t_tar, t_norm, s_max,
        )  # fmt: skip
        cap = p[_ALIGN_CAP]
        lc_old, lc_new = min(l_old, cap), min(l_new, cap)
        r_align = 0.0
        if st_old == ALIGNMENT:
            r_align = p[_W_ALIGN] * (lc_old - lc_new)  # Eq. (35)
        elif st_old >= SHOOTING:
            r_align = p[_W_SHOOT] * (lc_old - lc_new)  # Eq. (36)
        st = max(st_old, NAVIGATION)
        bonus = 0.0
        if st < ALIGNMENT and d_new < p[_EPS_ALIGN]:
            st = ALIGNMENT
            bonus += p[_R_BONUS]
            if cap < math.inf:  # potential-based entry: as if l_align had been at the cap
                r_align = p[_W_ALIGN] * (cap - lc_new)
        if st == ALIGNMENT and l_new < p[_EPS_SHOOT]:
            st = SHOOTING
            bonus += p[_R_BONUS]
        if st == SHOOTING and l_new < p[_EPS_FINAL]:
            ahead = (
                (r_tar[0] - pos_new[i, 0]) * tan_new[i, 0]
                + (r_tar[1] - pos_new[i, 1]) * tan_new[i, 1]
                + (r_tar[2] - pos_new[i, 2]) * tan_new[i, 2]
            )
            complete[i] = ahead >= 0.0
        if not use_stage:
            bonus = 0.0
            r_align = 0.0
        reward[i] = r_o + bonus + r_align
        terms[i, 0], terms[i, 1], terms[i, 2] = r_dist, r_angle, r_len
        terms[i, 3], terms[i, 4], terms[i, 5], terms[i, 6] = r_obs, r_manuf, bonus, r_align
        new_stage[i] = st
        l_new_out[i] = l_new
        n_coll[i] = c
        n_manuf[i] = m
    return reward, terms, new_stage, l_new_out, n_coll, n_manuf, complete
