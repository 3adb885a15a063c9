"""The batched routing MDP of Section 3.3: B episodes advanced by one call.

One step per row (Fig. 5): scale the action (Eq. 23), rotate the start frame by theta
at t = 0, append one zero-slope Hermite segment of kappa and tau and integrate it
(Eq. 12, 17-18, ``fpro.geometry.frenet.advance_segments``), test its N sample points
for collision and manufacturability (Eq. 30-31), score it (Eq. 25-36,
``fpro.env.reward``), observe (Eq. 21-22, ``fpro.env.observation``).

Episode ends (all rows decided without a Python loop over the batch):
- success: the completion test of ``fpro.env.reward`` holds and the straight lead-out
  along the end tangent to the target port (length = projection of r_tar - r on T) is
  collision-free; its r_dist, r_len and r_obs join the step's reward and its length the
  pipe length. A completion whose lead-out collides ends as a failure (collided);
- collision: a new sample point closer than diameter/2 + clearance to an obstacle ends
  the episode as a failure when ``EnvConfig.terminate_on_collision`` (default);
- leaving the scene bounds: failure;
- ``max_steps`` actions: truncation (``EnvConfig.max_steps``, by default from the task,
  ``fpro.env.task.horizon_steps``).

Autoreset is SAME_STEP: a finished row is reset inside ``step``; the returned obs row is
the new episode's first observation and ``info["final_obs"]`` holds the post-step
observation of every row (the last observation of finished rows). The episode
statistics in info are running values of every row, final where ``info["done"]``.

Bad actions: a NaN or infinite component is replaced by 0 (the middle of its range;
theta = 0) and the row flagged in ``info["invalid_action"]``; components outside
[-1, 1] are clipped. Other rows are untouched.

The episode is deterministic: the start pose is the task's, and ``seed`` only feeds
``np_random`` for API compatibility.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from fpro.env import kernels
from fpro.env.config import EnvConfig
from fpro.env.episode import EpisodeResult, episode_result
from fpro.env.observation import (
    ObservationLayout,
    ObservationScale,
    build_observation,
    fill_guide,
    observation_bounds,
)
from fpro.env.reward import (
    SUCCESS,
    TERMS,
    alignment_loss,
    angle_between,
    reward_params,
    segment_reward,
)
from fpro.env.shaping import (
    guide_array,
    guide_points,
    guide_potentials,
    potentials,
    setback_mm,
    shaped_reward,
    shaping_params,
)
from fpro.env.task import bind_task, horizon_steps, start_frame
from fpro.errors import InputError
from fpro.geometry.frenet import advance_segments
from fpro.scene import default_ray_directions

ACT_DIM = 4
#: Per-row episode statistics in the step info (running values; final where done).
EPISODE_KEYS = ("stage", "episode_return", "episode_length", "success", "l_align", "pl_mm",
                "collided", "mvr_percent", "end_angle_deg", "end_error_mm")  # fmt: skip


class BatchedRoutingCore:
    """B routing episodes of one task, stepped together (numpy in, numpy out).

    ``scene`` is a loaded scene, a built-in name (``"simple"``, ``"aeroengine"``) or a
    scene file; ``field`` overrides the scene's collision field (tests).
    """

    def __init__(
        self,
        scene: Any,
        task_name: str,
        num_envs: int,
        config: EnvConfig | None = None,
        seed: int | None = None,
        *,
        field: Any = None,
        guide: np.ndarray | None = None,
    ) -> None:
        self.scene, self.field, self.task, self.num_envs = bind_task(
            scene, task_name, num_envs, field)
        self.config = config if config is not None else EnvConfig()
        self.act_dim = ACT_DIM
        self.np_random = np.random.default_rng(seed)

        cfg, task = self.config, self.task
        self._radius = task.collision_radius
        self._r_tar = task.target_position
        self._t_tar = task.target_tangent
        r_min = self._r_min = task.limits.R_min_mm
        self._paper = cfg.reward.preset == "paper"
        if self._paper:
            self._params = reward_params(cfg.reward, cfg.s_max_mm, r_min)
        else:
            self._params = shaping_params(cfg.reward, cfg.s_max_mm, r_min)
        self._guide = self._bind_guide(guide)
        guide_length = None if self._guide is None else float(self._guide[-1, 3])
        self.max_steps = horizon_steps(task, cfg, guide_length)
        n_guide = cfg.guide_points if self._guide is not None else 0
        self._ahead = r_min * np.array([0.25 * 2.0**j for j in range(n_guide)])
        #: the approach point behind the target port (the fpro preset's r_app)
        self.approach_point = self._t_tar * -setback_mm(cfg.reward, r_min) + self._r_tar
        self._limits = kernels.action_limits(
            cfg.ds_min_mm, cfg.s_max_mm, task.limits.kappa_range, task.limits.tau_range,
            r_min if cfg.action_map == "feasible" else None,
        )  # fmt: skip
        self._method = cfg.integrator
        self._r_fail = cfg.reward.r_fail
        self._timeout_fails = not self._paper and cfg.reward.timeout_fails
        self._zero_terminal = not self._paper and cfg.reward.terminal_potential == "zero"
        self.ray_directions = default_ray_directions()
        probe = self._rays(task.start_position[None, :])
        self.layout = ObservationLayout(n_rays=probe.shape[1], local=cfg.goal_frame == "local",
                                        guide=n_guide)  # fmt: skip
        self.obs_dim = self.layout.dim
        self._scale = ObservationScale.build(
            (task.bounds_lo, task.bounds_hi),
            task.limits.kappa_range,
            task.limits.tau_range,
            cfg.ray_range_mm,
            cfg.obs_dist_scale_mm,
            self.approach_point,
        )
        self.obs_low, self.obs_high = observation_bounds(
            self.layout, self._scale, (task.bounds_lo, task.bounds_hi), self._r_tar, cfg.s_max_mm
        )
        self._obs0 = self._observe(
            task.start_position[None, :], task.start_frame[None], np.zeros(1), np.zeros(1),
            probe, np.zeros(1),
        )[0]  # fmt: skip
        self._l_align0 = float(
            alignment_loss(
                task.start_position, task.start_frame[0], self._r_tar, self._t_tar, cfg.s_max_mm
            )
        )
        self.episodes: list[EpisodeResult] = []
        self.last_terms = np.zeros((self.num_envs, len(TERMS)))
        self._allocate()
        self._phi0 = 0.0
        if not self._paper:
            self._phi0 = float(self._potential(
                task.start_position[None], task.start_frame[None, 0], np.zeros(1))[0][0])
        self.reset()

    def _bind_guide(self, guide: np.ndarray | None) -> np.ndarray | None:
        """The guide centre line as kernel rows when ``reward.guide`` asks for one and one
        is given; None otherwise (the approach potential, no guide observation)."""
        if self._paper or self.config.reward.guide == "none" or guide is None:
            return None
        return guide_array(guide)

    def _potential(
        self, position: np.ndarray, tangent: np.ndarray, sigma: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """(Phi, guide arc length) of states of the fpro preset (``fpro.env.shaping``)."""
        if self._guide is None:
            return potentials(position, tangent, self._r_tar, self._t_tar, self._params), sigma
        return guide_potentials(position, tangent, sigma, self._guide, self._t_tar, self._params)

    # ------------------------------------------------------------------ state
    def _allocate(self) -> None:
        b, h = self.num_envs, self.max_steps + 1
        self.position = np.empty((b, 3))
        self.frame = np.empty((b, 3, 3))
        self.kappa = np.empty(b)
        self.tau = np.empty(b)
        self.t = np.empty(b, np.int64)
        self.stage = np.empty(b, np.int8)
        self.theta = np.empty(b)
        self.node_s = np.zeros((b, h))  # node 0 (s = kappa = tau = 0) stays zero
        self.node_kappa = np.zeros((b, h))
        self.node_tau = np.zeros((b, h))
        self.ep_return = np.empty(b)
        self.n_collide = np.empty(b, np.int64)
        self.n_manuf = np.empty(b, np.int64)
        self.collided = np.empty(b, bool)
        self.success = np.empty(b, bool)
        self.l_align = np.empty(b)
        self.lead_out = np.empty(b)
        self.phi = np.zeros(b)  # potential of the current state (fpro preset)
        self.sigma = np.zeros(b)  # arc length of its guide projection (reward.guide)

    def _state_rows(self) -> tuple[np.ndarray, ...]:
        """The per-row state arrays in the order ``kernels.reset_rows`` takes them."""
        return (self.position, self.frame, self.kappa, self.tau, self.theta, self.ep_return,
                self.lead_out, self.t, self.stage, self.n_collide, self.n_manuf,
                self.collided, self.success, self.l_align)  # fmt: skip

    def _reset_rows(self, done: np.ndarray, obs: np.ndarray, explore: bool = False) -> None:
        """Rows ``done`` back to the start port; with ``explore`` (an autoreset of a core
        that does not record episodes) a ``guide_starts`` fraction of them starts at a
        random point of the guide instead."""
        task = self.task
        kernels.reset_rows(done, task.start_position, task.start_frame, self._l_align0,
                           self._obs0, obs, *self._state_rows())  # fmt: skip
        self.phi[done] = self._phi0
        self.sigma[done] = 0.0
        fraction = self.config.guide_starts
        if explore and fraction > 0.0 and self._guide is not None:
            rows = np.flatnonzero(done & (self.np_random.random(self.num_envs) < fraction))
            if len(rows):
                self._start_on_guide(rows, obs)

    def _start_on_guide(self, rows: np.ndarray, obs: np.ndarray) -> None:
        """Start ``rows`` at random guide points, tangent along the guide, kappa = tau = 0,
        the start frame rule of ``fpro.env.task`` (theta still turns it at t = 0)."""
        guide = self._guide
        sigma = self.np_random.uniform(0.0, guide[-1, 3], len(rows))
        k = np.clip(np.searchsorted(guide[:, 3], sigma) - 1, 0, len(guide) - 2)
        w = ((sigma - guide[k, 3]) / (guide[k + 1, 3] - guide[k, 3]))[:, None]
        position = guide[k, :3] + w * (guide[k + 1, :3] - guide[k, :3])
        frames = np.stack([start_frame(t) for t in guide[k + 1, :3] - guide[k, :3]])
        self.position[rows], self.frame[rows] = position, frames
        self.phi[rows], self.sigma[rows] = self._potential(position, frames[:, 0], sigma)
        self.l_align[rows] = alignment_loss(position, frames[:, 0], self._r_tar, self._t_tar,
                                            self.config.s_max_mm)  # fmt: skip
        zeros = np.zeros(len(rows))
        obs[rows] = self._observe(position, frames, zeros, zeros, self._rays(position),
                                  self.sigma[rows])  # fmt: skip

    def reset(self, seed: int | None = None) -> np.ndarray:
        """Reset every row; returns the first observations (B, obs_dim) float32."""
        if seed is not None:
            self.np_random = np.random.default_rng(seed)
        obs = np.empty((self.num_envs, self.obs_dim), np.float32)
        self._reset_rows(np.ones(self.num_envs, bool), obs)
        self.episodes = []
        return obs

    # ------------------------------------------------------------------ actions
    def _actions(self, actions: np.ndarray) -> np.ndarray:
        a = np.asarray(actions)
        if a.shape != (self.num_envs, ACT_DIM) or a.dtype.kind not in "fiu":
            raise InputError(
                f"must be numbers of shape ({self.num_envs}, {ACT_DIM})",
                field="actions",
                value=f"{a.dtype} {a.shape}",
            )
        return a

    def scale_actions(self, actions: np.ndarray) -> tuple[np.ndarray, ...]:
        """(ds, kappa, tau, theta, invalid) of Eq. (23) from [-1, 1] actions (B, 4):
        ds in [ds_min, s_max] mm, kappa and tau in the scene's Eq. (20) ranges, theta in
        [-pi, pi]; ``invalid`` marks rows that had a non-finite component (set to 0)."""
        return kernels.scale_actions(self._actions(actions), self._limits)

    # ------------------------------------------------------------------ step
    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Advance every row by one action; SAME_STEP autoreset (see the module doc)."""
        cfg, task = self.config, self.task
        ds, k1, t1, theta, invalid = kernels.scale_actions(self._actions(actions), self._limits)
        #: the step's pipe length in units of s_max (info["duration"], semi-Markov discount)
        self._duration = ds / cfg.s_max_mm
        kernels.rotate_start_frames(self.t, self.frame, theta, self.theta)
        res = advance_segments(
            self.position, self.frame, self.kappa, k1, self.tau, t1, ds,
            n_sub=cfg.n_samples, method=self._method, keep_samples=True,
        )  # fmt: skip
        hit = self.field.collides(res.points[:, 1:], self._radius)
        if self._paper:
            reward, terms, stage, l_new, n_coll, n_manuf, complete = segment_reward(
                self.position, self.frame[:, 0], res.position, res.frame[:, 0], ds, hit,
                res.kappa[:, 1:], res.tau[:, 1:], self.stage, self._r_tar, self._t_tar,
                self._params,
            )  # fmt: skip
        else:
            phi_new, sigma_new = self._potential(res.position, res.frame[:, 0], self.sigma)
            reward, terms, stage, l_new, n_coll, n_manuf, complete = shaped_reward(
                self.phi, phi_new, res.position, res.frame[:, 0], ds, hit, res.kappa[:, 1:],
                res.tau[:, 1:], self.stage, self._r_tar, self._t_tar, self._params,
            )  # fmt: skip
            self.phi, self.sigma = phi_new, sigma_new
        terminated, truncated, attempt, seg_hit = kernels.commit(
            self.t, self.node_s, self.node_kappa, self.node_tau, self.position, self.frame,
            self.kappa, self.tau, self.stage, self.l_align, self.n_collide, self.n_manuf,
            self.collided, res.position, res.frame, ds, k1, t1, stage, l_new, n_coll, n_manuf,
            complete, task.bounds_lo, task.bounds_hi, self.max_steps, cfg.terminate_on_collision,
        )  # fmt: skip
        if attempt.any():
            rows = np.flatnonzero(attempt)
            clear = self._lead_out(rows, reward, terms)
            if not self._paper:  # a blocked lead-out is no end: the route goes on
                blocked = rows[~clear]
                terminated[blocked] = False
                truncated[blocked] = self.t[blocked] >= self.max_steps
        if self._timeout_fails:  # the horizon is part of the task: running out is a failure
            terminated, truncated = terminated | truncated, np.zeros_like(truncated)
        if self._zero_terminal and terminated.any():  # timeouts included when they fail
            rows = np.flatnonzero(terminated)
            tangent = self.frame[rows, 0]
            end = self.position[rows] + self.lead_out[rows, None] * tangent
            phi, _ = self._potential(end, tangent, self.sigma[rows])
            reward[rows] -= cfg.reward.shaping_gamma * phi
        if self._r_fail:
            reward -= self._r_fail * (terminated & ~self.success)
        self.ep_return += reward
        self.last_terms = terms

        final_obs = self._observe(res.position, res.frame, k1, t1, self._rays(res.position),
                                  self.sigma)  # fmt: skip
        done = terminated | truncated
        info = self._info(done, invalid, seg_hit, final_obs)
        obs = final_obs.copy()
        if done.any():
            if cfg.record_episodes:
                self.episodes.extend(self.episode(i) for i in np.flatnonzero(done))
            self._reset_rows(done, obs, explore=not cfg.record_episodes)
        return obs, reward, terminated, truncated, info

    def _observe(self, position: np.ndarray, frame: np.ndarray, kappa: np.ndarray,
                 tau: np.ndarray, rays: np.ndarray, sigma: np.ndarray) -> np.ndarray:  # fmt: skip
        """Observation rows of states (``fpro.env.observation``), the guide block included."""
        out = np.empty((len(position), self.obs_dim), np.float32)
        build_observation(position, frame, kappa, tau, rays, self._r_tar, self._t_tar,
                          self._scale, out=out, local=self.layout.local)  # fmt: skip
        if self.layout.guide:
            points = guide_points(sigma, self._ahead, self._guide, self._t_tar)
            fill_guide(position, frame, points, self._ahead, self.layout.base_dim, out)
        return out

    def _rays(self, points: np.ndarray) -> np.ndarray:
        """d_t of Eq. (21): free distance along the fixed world directions, (M, K)."""
        return np.asarray(
            self.field.ray_distances(points, self.ray_directions, self.config.ray_range_mm)
        )

    def _lead_out(self, rows: np.ndarray, reward: np.ndarray, terms: np.ndarray) -> np.ndarray:
        """Straight lead-out of the completing ``rows``: collision check and reward; returns
        which lead-outs are clear. The paper preset ends a blocked one as a failure; the
        fpro preset does not take it and the route goes on."""
        cfg, p = self.config, self.config.reward
        start = self.position[rows]
        tangent = self.frame[rows, 0]
        length = np.maximum(np.einsum("ij,ij->i", self._r_tar - start, tangent), 0.0)
        m = max(1, math.ceil(float(length.max()) / cfg.lead_out_spacing_mm))
        u = np.arange(1, m + 1) / m
        pts = start[:, None, :] + (length[:, None] * u)[:, :, None] * tangent[:, None, :]
        hit = np.asarray(self.field.collides(pts.reshape(-1, 3), self._radius)).reshape(-1, m)
        end = start + length[:, None] * tangent
        r_obs = -hit.mean(axis=1)
        clear = ~hit.any(axis=1)
        if self._paper:
            r_dist = np.linalg.norm(start - self._r_tar, axis=1) - np.linalg.norm(
                end - self._r_tar, axis=1
            )
            reward[rows] += p.w_dist * r_dist - p.w_len * length + p.w_obs * r_obs
            terms[rows, 0] += r_dist
            terms[rows, 2] -= length
            terms[rows, 3] += r_obs
            self.lead_out[rows] = length
            self.collided[rows] |= ~clear
        else:  # only a clear lead-out is taken: its shaping, length and the bonus
            phi = self.phi[rows]
            phi_end, _ = self._potential(end, tangent, self.sigma[rows])
            # the step's shaping gamma Phi(start) - Phi(s_t) becomes gamma Phi(end) - Phi(s_t)
            r_dist = p.shaping_gamma * (phi_end - phi) * clear
            taken = length * clear
            reward[rows] += r_dist - p.w_len * taken + p.r_success * clear
            terms[rows, 0] += r_dist
            terms[rows, 2] -= taken
            terms[rows, 5] += p.r_success * clear
            self.lead_out[rows] = taken
        self.success[rows] = clear
        self.stage[rows[clear]] = SUCCESS
        return clear

    def _info(
        self, done: np.ndarray, invalid: np.ndarray, seg_hit: np.ndarray, final_obs: np.ndarray
    ) -> dict[str, Any]:
        stats = kernels.episode_stats(
            self.t, self.stage, self.ep_return, self.success, self.l_align, self.node_s,
            self.lead_out, self.collided, self.n_manuf, self.config.n_samples,
        )  # fmt: skip
        # end errors: after the lead-out of a success, else at the segment end
        tangent = self.frame[:, 0]
        end = self.position + self.lead_out[:, None] * tangent
        angle = np.degrees(angle_between(tangent, self._t_tar))
        error = np.linalg.norm(end - self._r_tar, axis=1) + self._r_min * np.radians(angle)
        info = dict(zip(EPISODE_KEYS, (*stats, angle, error), strict=True))
        info.update(done=done, final_obs=final_obs, invalid_action=invalid, collision=seg_hit,
                    duration=self._duration)  # fmt: skip
        return info

    def episode(self, i: int) -> EpisodeResult:
        """Row ``i``'s episode so far (its nodes, theta and any lead-out) as a pipe."""
        t = int(self.t[i])
        if t == 0:
            raise InputError("has no segment yet (t = 0)", field="row", value=i)
        return episode_result(
            self.task,
            self.field,
            s=self.node_s[i, : t + 1],
            kappa=self.node_kappa[i, : t + 1],
            tau=self.node_tau[i, : t + 1],
            theta=float(self.theta[i]),
            lead_out_mm=float(self.lead_out[i]),
            success=bool(self.success[i]),
            episode_return=float(self.ep_return[i]),
            s_max_mm=self.config.s_max_mm,
        )

    # ------------------------------------------------------------------ rollouts
    def pop_episodes(self) -> list[EpisodeResult]:
        """The episodes finished since the last call (``record_episodes=True``)."""
        out, self.episodes = self.episodes, []
        return out

    def rollout_paths(self, policy: Any, n_episodes: int) -> list[EpisodeResult]:
        """Reset, run ``policy(obs (B, obs_dim)) -> actions (B, 4)`` until ``n_episodes``
        episodes have finished, and return the first ``n_episodes`` as EpisodeResults."""
        record = self.config.record_episodes
        self.config = self.config.model_copy(update={"record_episodes": True})
        try:
            obs = self.reset()
            done: list[EpisodeResult] = []
            while len(done) < n_episodes:
                obs, *_ = self.step(policy(obs))
                done.extend(self.pop_episodes())
        finally:
            self.config = self.config.model_copy(update={"record_episodes": record})
        return done[:n_episodes]
