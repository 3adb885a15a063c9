"""Compiled per-row bookkeeping of the batched core (numba, one loop over the batch each).

Hand-written rather than numpy because a step at small batch sizes is dominated by the
per-call cost of numpy's small-array operations (a few microseconds each); one compiled
call replaces a few dozen of them. The maths lives in ``fpro.env.reward``,
``fpro.geometry`` and ``fpro.manufacturing.feasible``; these kernels only scale actions
(Eq. 23), rotate start frames by theta (the convention of
``fpro.geometry.frenet.rotate_frame_about_tangent``), commit the integrated segment to the
state, decide the episode ends and reset rows.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from fpro.manufacturing.feasible import tau_reach_kernel

# Layout of the action-scaling limits vector.
_DS_MIN, _S_MAX, _K_LO, _K_HI, _T_LO, _T_HI, _INV_R_MIN = 0, 1, 2, 3, 4, 5, 6


def action_limits(
    ds_min: float,
    s_max: float,
    kappa_range: tuple[float, float],
    tau_range: tuple[float, float],
    r_min: float | None = None,
) -> np.ndarray:
    """Pack the ranges of Eq. (23) for the kernels; with ``r_min`` the node's (kappa, tau)
    is also kept inside the Eq. (11) disk kappa^2 + tau^2 <= kappa / R_min."""
    inv_r = 0.0 if r_min is None else 1.0 / r_min
    return np.array([ds_min, s_max, *kappa_range, *tau_range, inv_r], dtype=np.float64)


@njit(cache=True)
def scale_actions(
    actions: np.ndarray, lim: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(ds, kappa, tau, theta, invalid) from actions (B, 4) in [-1, 1] (Eq. 23).

    A non-finite component becomes 0 and flags its row; components are clipped to
    [-1, 1]; then ds in [ds_min, s_max], kappa and tau in their ranges, theta in [-pi, pi].

    With the Eq. (11) disk in ``lim`` (``action_limits(..., r_min)``) tau maps into the
    range the node's kappa allows, |tau| <= sqrt(kappa/R_min - kappa^2)
    (``fpro.manufacturing.feasible.tau_reach_kernel``), intersected with the tau range.
    The disk and the box are convex and a zero-slope Hermite segment blends kappa and tau
    with one weight, so every point of a segment between two feasible nodes is feasible:
    MVR 0 by construction.
    """
    b = actions.shape[0]
    ds = np.empty(b)
    kappa = np.empty(b)
    tau = np.empty(b)
    theta = np.empty(b)
    invalid = np.zeros(b, np.bool_)
    for i in range(b):
        x = np.empty(4)
        for c in range(4):
            v = float(actions[i, c])
            if not math.isfinite(v):
                v = 0.0
                invalid[i] = True
            x[c] = min(max(v, -1.0), 1.0)
        ds[i] = lim[_DS_MIN] + (lim[_S_MAX] - lim[_DS_MIN]) * 0.5 * (x[0] + 1.0)
        kappa[i] = lim[_K_LO] + (lim[_K_HI] - lim[_K_LO]) * 0.5 * (x[1] + 1.0)
        t_lo, t_hi = lim[_T_LO], lim[_T_HI]
        if lim[_INV_R_MIN] > 0.0:
            reach = tau_reach_kernel(kappa[i], lim[_INV_R_MIN])
            t_lo, t_hi = max(t_lo, -reach), min(t_hi, reach)
            if t_lo > t_hi:  # a tau range that excludes 0 leaves no feasible tau
                t_lo = t_hi = 0.0
        tau[i] = t_lo + (t_hi - t_lo) * 0.5 * (x[2] + 1.0)
        theta[i] = math.pi * x[3]
    return ds, kappa, tau, theta, invalid


@njit(cache=True)
def rotate_start_frames(
    t: np.ndarray, frame: np.ndarray, theta_new: np.ndarray, theta: np.ndarray
) -> None:
    """Rows at t = 0: N' = cos N + sin B, B' = cos B - sin N (Eq. 23); keeps theta."""
    for i in range(t.shape[0]):
        if t[i] != 0:
            continue
        c, s = math.cos(theta_new[i]), math.sin(theta_new[i])
        for a in range(3):
            n, bb = frame[i, 1, a], frame[i, 2, a]
            frame[i, 1, a] = c * n + s * bb
            frame[i, 2, a] = c * bb - s * n
        theta[i] = theta_new[i]


@njit(cache=True)
def commit(
    t: np.ndarray,
    node_s: np.ndarray,
    node_kappa: np.ndarray,
    node_tau: np.ndarray,
    position: np.ndarray,
    frame: np.ndarray,
    kappa: np.ndarray,
    tau: np.ndarray,
    stage: np.ndarray,
    l_align: np.ndarray,
    n_collide: np.ndarray,
    n_manuf: np.ndarray,
    collided: np.ndarray,
    new_position: np.ndarray,
    new_frame: np.ndarray,
    ds: np.ndarray,
    new_kappa: np.ndarray,
    new_tau: np.ndarray,
    new_stage: np.ndarray,
    new_l_align: np.ndarray,
    seg_collide: np.ndarray,
    seg_manuf: np.ndarray,
    complete: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    max_steps: int,
    terminate_on_collision: bool,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Append the new node and segment end to every row's state; decide the ends.

    Returns ``(terminated, truncated, attempt, hit)``: terminated by leaving the bounds,
    by a collision (when configured) or by a completion ``attempt`` (whose lead-out the
    caller checks); truncated after ``max_steps`` actions otherwise; ``hit`` marks rows
    whose new segment collided.
    """
    b = t.shape[0]
    terminated = np.zeros(b, np.bool_)
    truncated = np.zeros(b, np.bool_)
    attempt = np.zeros(b, np.bool_)
    hit = np.zeros(b, np.bool_)
    for i in range(b):
        k = t[i]
        node_s[i, k + 1] = node_s[i, k] + ds[i]
        node_kappa[i, k + 1] = new_kappa[i]
        node_tau[i, k + 1] = new_tau[i]
        t[i] = k + 1
        out = False
        for a in range(3):
            p = new_position[i, a]
            position[i, a] = p
            if p < lo[a] or p > hi[a]:
                out = True
            for r in range(3):
                frame[i, r, a] = new_frame[i, r, a]
        kappa[i] = new_kappa[i]
        tau[i] = new_tau[i]
        stage[i] = new_stage[i]
        l_align[i] = new_l_align[i]
        n_collide[i] += seg_collide[i]
        n_manuf[i] += seg_manuf[i]
        hit[i] = seg_collide[i] > 0
        collided[i] = collided[i] or hit[i]
        end = out or (hit[i] and terminate_on_collision)
        if not end and complete[i]:
            attempt[i] = True
            end = True
        terminated[i] = end
        truncated[i] = (not end) and t[i] >= max_steps
    return terminated, truncated, attempt, hit


@njit(cache=True)
def reset_rows(
    done: np.ndarray,
    start_position: np.ndarray,
    start_frame: np.ndarray,
    l_align0: float,
    obs0: np.ndarray,
    obs: np.ndarray,
    position: np.ndarray,
    frame: np.ndarray,
    kappa: np.ndarray,
    tau: np.ndarray,
    theta: np.ndarray,
    ep_return: np.ndarray,
    lead_out: np.ndarray,
    t: np.ndarray,
    stage: np.ndarray,
    n_collide: np.ndarray,
    n_manuf: np.ndarray,
    collided: np.ndarray,
    success: np.ndarray,
    l_align: np.ndarray,
) -> None:
    """Rows where ``done``: back to the start port (t = 0, startup) with the first
    observation. Node 0 (s = kappa = tau = 0) is never overwritten, so the node arrays
    need no reset."""
    for i in range(done.shape[0]):
        if not done[i]:
            continue
        for a in range(3):
            position[i, a] = start_position[a]
            for r in range(3):
                frame[i, r, a] = start_frame[r, a]
        kappa[i] = 0.0
        tau[i] = 0.0
        theta[i] = 0.0
        ep_return[i] = 0.0
        lead_out[i] = 0.0
        t[i] = 0
        stage[i] = 0
        n_collide[i] = 0
        n_manuf[i] = 0
        collided[i] = False
        success[i] = False
        l_align[i] = l_align0
        for j in range(obs0.shape[0]):
            obs[i, j] = obs0[j]


@njit(cache=True)
def episode_stats(
    t: np.ndarray,
    stage: np.ndarray,
    ep_return: np.ndarray,
    success: np.ndarray,
    l_align: np.ndarray,
    node_s: np.ndarray,
    lead_out: np.ndarray,
    collided: np.ndarray,
    n_manuf: np.ndarray,
    n_samples: int,
) -> tuple[np.ndarray, ...]:
    """Fresh copies of the running episode statistics (``core.EPISODE_KEYS`` order):
    stage, return, length, success, l_align, PL (path plus lead-out, mm), collided and
    MVR (percent of the N-per-segment sample points breaking Eq. 11)."""
    b = t.shape[0]
    pl = np.empty(b)
    mvr = np.empty(b)
    for i in range(b):
        pl[i] = node_s[i, t[i]] + lead_out[i]
        mvr[i] = 100.0 * n_manuf[i] / max(t[i] * n_samples, 1)
    return (stage.copy(), ep_return.copy(), t.copy(), success.copy(), l_align.copy(), pl,
            collided.copy(), mvr)  # fmt: skip
