"""The Cartesian routing MDP of SLPR and m-SLPR (Section 4.2): B NURBS routes at once.

The route is one clamped NURBS curve (degree 3 for SLPR, 4 for m-SLPR) with n_free + 4
control points: the start port, the start port + ``port_handle_mm`` along its direction,
n_free free points, the approach point (target port + ``port_handle_mm`` along the port's
outward direction) and the target port. The fixed pairs impose the port tangents, so every
curve meets both ports exactly (position and direction).

One step places the next free control point (the action of Section 4.2: a bounded step in
space plus its weight), ``a`` in [-1, 1]^4:

- Q_{t+1} = Q_t + (P_app - Q_t) / (n_free - t + 1) + step_mm * a[:3] (Q_0 = the start
  handle): a zero action advances evenly towards the approach point; the point is kept
  inside the scene bounds;
- its weight is hi**a[3] for a[3] >= 0 and lo**(-a[3]) below (``weight_range``, 1 at 0);
- the points not yet placed lie evenly on the segment from Q_{t+1} to P_app (weight 1),
  so after every step the curve is a complete route from port to port.

Reward: each step is paid the change of the curve's objective Phi (length, colliding
length at ``field.collides`` with diameter/2 + clearance, length breaking the constraint:
kappa > 1/R_min for SLPR, Eq. 11 for m-SLPR; ``SplineRewardConfig``), so an episode's
return is Phi(final) - Phi(straight start curve) plus ``r_bonus`` when the final curve is
collision-free. Curvature and torsion are analytic (``fpro.methods.cartesian.nurbs``) at
``samples_per_span`` parameters per knot span; lengths are trapezoid sums of |C'| du.

Observation (float32): t / n_free; the last placed point (scene box scaled to [-1, 1]);
P_app - Q_t / obs_dist_scale; the next default point - Q_t / step_mm; the free distances
along 26 directions (Eq. 21's d_t, / ray_range) at Q_t and at the next default point; the
current curve's colliding and constraint-breaking length fractions and L / L_0 - 1.

An episode ends (terminated) after n_free steps. The contract is
``fpro.env.core.BatchedRoutingCore``'s (and ``fpro.agents.envs.BatchedCore``): same-step
autoreset, ``info["final_obs"]``, ``info["done"]`` and the per-row episode statistics
``episode_return, episode_length, success, l_align, pl_mm, stage, collided, mvr_percent``.
``success``: the final curve is collision-free at the samples; ``stage`` is the env's
SUCCESS for those and NAVIGATION otherwise; ``l_align`` is Eq. (32) at the curve's end.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from fpro.env.core import ACT_DIM, EPISODE_KEYS
from fpro.env.reward import NAVIGATION, SUCCESS, alignment_loss
from fpro.env.task import bind_task
from fpro.errors import InputError
from fpro.manufacturing.constraints import mvr_violations
from fpro.manufacturing.feasible import EQ11_RTOL, eq11_ok
from fpro.methods.cartesian.config import SplineRouterConfig
from fpro.methods.cartesian.nurbs import (
    NurbsCurve,
    basis_matrices,
    clamped_uniform_knots,
    curvature_torsion,
    evaluate_batch,
)
from fpro.scene import default_ray_directions


@dataclass(frozen=True)
class CurveStats:
    """Per-row measures of the current curves at the training samples (B,) each."""

    phi: np.ndarray  # objective Phi
    length: np.ndarray  # mm
    obs_fraction: np.ndarray  # colliding length / length
    bad_fraction: np.ndarray  # constraint-breaking length / length
    mvr_percent: np.ndarray  # length share breaking the MVR rules (Eq. 11, die), percent
    collided: np.ndarray  # any sample collides
    l_align: np.ndarray  # Eq. (32) at the end


@dataclass(frozen=True)
class SplineEpisode:
    """A finished episode: its final curve and return."""

    curve: NurbsCurve
    episode_return: float
    success: bool


class SplineRoutingCore:
    """B Cartesian NURBS routing episodes of one task (numpy in, numpy out)."""

    def __init__(
        self,
        scene: Any,
        task_name: str,
        num_envs: int,
        config: SplineRouterConfig | None = None,
        seed: int | None = None,
        *,
        field: Any = None,
    ) -> None:
        self.scene, self.field, task, self.num_envs = bind_task(scene, task_name, num_envs,
                                                                 field)
        self.task = task
        self.config = cfg = config if config is not None else SplineRouterConfig.slpr()
        self.act_dim = ACT_DIM
        self.np_random = np.random.default_rng(seed)

        k = cfg.n_free
        self.n_ctrl = k + 4
        self.knots = clamped_uniform_knots(self.n_ctrl, cfg.degree)
        spans = self.n_ctrl - cfg.degree
        self.u = np.linspace(0.0, float(spans), spans * cfg.samples_per_span + 1)
        self._basis = basis_matrices(self.knots, cfg.degree, self.u, order=3)
        du = self.u[1] - self.u[0]
        self._u_weights = np.full(self.u.size, du)
        self._u_weights[[0, -1]] = 0.5 * du

        handle = cfg.port_handle_mm
        start, t0 = task.start_position, task.start_frame[0]
        self.approach = task.target_position - handle * task.target_tangent
        self._head = np.stack([start, start + handle * t0])
        self._radius = task.collision_radius
        self._kappa_max = float(task.limits.kappa_range[1])
        self._lo, self._hi = task.bounds_lo, task.bounds_hi
        self._centre, self._half = 0.5 * (self._lo + self._hi), 0.5 * (self._hi - self._lo)
        self.ray_directions = default_ray_directions()
        n_rays = len(self.ray_directions)
        self.obs_dim = 1 + 3 + 3 + 3 + 2 * n_rays + 3

        self._ctrl0 = self._default_controls()
        self._stats0 = self._measure(self._ctrl0[None], np.ones((1, self.n_ctrl)))
        self._length0 = float(self._stats0.length[0])
        self._obs0 = self._observe(self._ctrl0[None], np.zeros(1, np.int64), self._stats0)[0]
        self.episodes: list[SplineEpisode] = []
        self.reset()

    # ------------------------------------------------------------------ state
    def _default_controls(self) -> np.ndarray:
        """(n, 3) control points of a fresh episode: free points evenly on the segment from
        the start handle to the approach point."""
        k = self.config.n_free
        handle = self._head[1]
        frac = np.arange(1, k + 1)[:, None] / (k + 1)
        free = handle + frac * (self.approach - handle)
        tail = np.stack([self.approach, self.task.target_position])
        return np.concatenate([self._head, free, tail])

    def reset(self, seed: int | None = None) -> np.ndarray:
        """Reset every row; returns the first observations (B, obs_dim) float32."""
        if seed is not None:
            self.np_random = np.random.default_rng(seed)
        b = self.num_envs
        self.ctrl = np.repeat(self._ctrl0[None], b, axis=0)
        self.weights = np.ones((b, self.n_ctrl))
        self.t = np.zeros(b, np.int64)
        self.ep_return = np.zeros(b)
        self.success = np.zeros(b, bool)
        self.stats = CurveStats(*(np.repeat(v, b, axis=0) for v in vars(self._stats0).values()))
        self.episodes = []
        return np.repeat(self._obs0[None], b, axis=0)

    def _reset_rows(self, rows: np.ndarray, obs: np.ndarray) -> None:
        self.ctrl[rows] = self._ctrl0
        self.weights[rows] = 1.0
        self.t[rows] = 0
        self.ep_return[rows] = 0.0
        self.success[rows] = False
        for name, value in vars(self._stats0).items():
            getattr(self.stats, name)[rows] = value[0]
        obs[rows] = self._obs0

    # ------------------------------------------------------------------ measures
    def _measure(self, ctrl: np.ndarray, weights: np.ndarray) -> CurveStats:
        """Objective and statistics of curves (B, n, 3) at the training samples."""
        cfg, rw, task = self.config, self.config.reward, self.task
        d = evaluate_batch(self._basis, ctrl, weights)
        ds = np.linalg.norm(d[1], axis=-1) * self._u_weights
        length = ds.sum(axis=1)
        hit = np.asarray(self.field.collides(d[0], self._radius))
        kappa, tau = curvature_torsion(d[1], d[2], d[3])
        if cfg.constraint == "eq11":
            bad = ~eq11_ok(kappa, tau, task.limits.R_min_mm)
        else:
            bad = kappa > self._kappa_max * (1.0 + EQ11_RTOL)  # kappa = 1/R_min passes
        mvr = mvr_violations(kappa, tau, task.limits, task.machine)
        l_obs, l_bad = (hit * ds).sum(axis=1), (bad * ds).sum(axis=1)
        phi = -(rw.w_len * length + (rw.w_obs * l_obs + rw.w_manuf * l_bad) / rw.s_ref_mm)
        end_t = d[1][:, -1]
        l_align = alignment_loss(
            d[0][:, -1], end_t / np.linalg.norm(end_t, axis=-1, keepdims=True),
            task.target_position, task.target_tangent, rw.s_ref_mm,
        )  # fmt: skip
        return CurveStats(
            phi=phi,
            length=length,
            obs_fraction=l_obs / length,
            bad_fraction=l_bad / length,
            mvr_percent=100.0 * (mvr * ds).sum(axis=1) / length,
            collided=hit.any(axis=1),
            l_align=np.asarray(l_align, float),
        )

    def _observe(self, ctrl: np.ndarray, t: np.ndarray, stats: CurveStats) -> np.ndarray:
        cfg = self.config
        rows = np.arange(len(ctrl))
        last = ctrl[rows, 1 + t]
        ahead = ctrl[rows, 2 + t]  # the next default point; the approach point at the end
        rays = np.asarray(self.field.ray_distances(
            np.concatenate([last, ahead]), self.ray_directions, cfg.ray_range_mm
        )) / cfg.ray_range_mm  # fmt: skip
        return np.concatenate([
            (t / cfg.n_free)[:, None],
            (last - self._centre) / self._half,
            (self.approach - last) / cfg.obs_dist_scale_mm,
            (ahead - last) / cfg.step_mm,
            rays[: len(rows)],
            rays[len(rows):],
            stats.obs_fraction[:, None],
            stats.bad_fraction[:, None],
            (stats.length / self._length0 - 1.0)[:, None],
        ], axis=1).astype(np.float32)  # fmt: skip

    # ------------------------------------------------------------------ step
    def _actions(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a = np.asarray(actions)
        if a.shape != (self.num_envs, ACT_DIM) or a.dtype.kind not in "fiu":
            raise InputError(
                f"must be numbers of shape ({self.num_envs}, {ACT_DIM})",
                field="actions",
                value=f"{a.dtype} {a.shape}",
            )
        a = a.astype(np.float64)
        bad = ~np.isfinite(a)
        invalid = bad.any(axis=1)
        return np.clip(np.where(bad, 0.0, a), -1.0, 1.0), invalid

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Place one control point per row; SAME_STEP autoreset (see the module doc)."""
        cfg = self.config
        a, invalid = self._actions(actions)
        k, rows, t = cfg.n_free, np.arange(self.num_envs), self.t
        prev = self.ctrl[rows, 1 + t]
        remaining = (k - t).astype(np.float64)
        new = prev + (self.approach - prev) / (remaining + 1.0)[:, None] + cfg.step_mm * a[:, :3]
        new = np.clip(new, self._lo, self._hi)
        lo, hi = cfg.weight_range
        weight = np.where(a[:, 3] >= 0.0, hi ** a[:, 3], lo ** (-a[:, 3]))
        self.ctrl[rows, 2 + t] = new
        self.weights[rows, 2 + t] = weight
        # the points not yet placed: evenly from the new point to the approach point
        f = np.arange(k)[None, :]
        unplaced = f > t[:, None]
        frac = (f - t[:, None]) / remaining[:, None]
        lay = new[:, None, :] + frac[..., None] * (self.approach - new)[:, None, :]
        free = self.ctrl[:, 2 : 2 + k]
        free[unplaced] = lay[unplaced]
        self.weights[:, 2 : 2 + k][unplaced] = 1.0
        self.t = t = t + 1

        stats = self._measure(self.ctrl, self.weights)
        reward = stats.phi - self.stats.phi
        terminated = t >= k
        clear = terminated & ~stats.collided
        reward += cfg.reward.r_bonus * clear
        self.success = clear
        self.stats = stats
        self.ep_return += reward

        final_obs = self._observe(self.ctrl, t, stats)
        truncated = np.zeros(self.num_envs, bool)
        info = self._info(terminated, invalid, final_obs)
        obs = final_obs.copy()
        if terminated.any():
            done_rows = np.flatnonzero(terminated)
            if cfg.record_episodes:
                self.episodes.extend(self._episode(i) for i in done_rows)
            self._reset_rows(done_rows, obs)
        return obs, reward, terminated, truncated, info

    def _info(self, done: np.ndarray, invalid: np.ndarray, final_obs: np.ndarray) -> dict[str, Any]:
        s = self.stats
        unmeasured = (np.full(self.num_envs, np.nan),)  # end angle and end error: not here
        values = (np.where(self.success, SUCCESS, NAVIGATION).astype(np.int8),
                  self.ep_return.copy(), self.t.copy(), self.success.copy(), s.l_align.copy(),
                  s.length.copy(), s.collided.copy(), s.mvr_percent.copy(),
                  *unmeasured, *unmeasured)  # fmt: skip
        info: dict[str, Any] = dict(zip(EPISODE_KEYS, values, strict=True))
        info.update(done=done, final_obs=final_obs, invalid_action=invalid,
                    collision=s.collided.copy())  # fmt: skip
        return info

    # ------------------------------------------------------------------ curves
    def curve(self, i: int) -> NurbsCurve:
        """Row ``i``'s current curve (a complete port-to-port route at every step)."""
        return NurbsCurve(self.ctrl[i].copy(), self.weights[i].copy(), self.config.degree,
                          self.knots.copy())  # fmt: skip

    def _episode(self, i: int) -> SplineEpisode:
        return SplineEpisode(self.curve(i), float(self.ep_return[i]), bool(self.success[i]))

    def pop_episodes(self) -> list[SplineEpisode]:
        """The episodes finished since the last call (``record_episodes=True``)."""
        out, self.episodes = self.episodes, []
        return out

    def rollout(self, policy: Any, n_episodes: int) -> list[SplineEpisode]:
        """Reset, run ``policy(obs (B, obs_dim)) -> actions (B, 4)`` until ``n_episodes``
        episodes have finished, and return the first ``n_episodes``."""
        record = self.config.record_episodes
        self.config = self.config.model_copy(update={"record_episodes": True})
        try:
            obs = self.reset()
            done: list[SplineEpisode] = []
            while len(done) < n_episodes:
                obs, *_ = self.step(policy(obs))
                done.extend(self.pop_episodes())
        finally:
            self.config = self.config.model_copy(update={"record_episodes": record})
        return done[:n_episodes]
