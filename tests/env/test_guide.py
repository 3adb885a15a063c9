"""The guided reward (``reward.guide = route``): the potential, the observation, the horizon."""

from __future__ import annotations

import numpy as np
import pytest

from fpro.env import BatchedRoutingCore, EnvConfig, RewardConfig
from fpro.env.shaping import guide_array, guide_potentials, shaping_params
from fpro.env.task import MIN_HORIZON_STEPS, RoutingTask, horizon_steps
from fpro.scene import load_scene

GUIDED = EnvConfig(reward=RewardConfig(guide="route"))


def _arc_guide(n: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """A straight leg, a quarter circle of radius 150 mm and another leg (points, tangents)."""
    s = np.linspace(0.0, 1.0, n)
    leg = np.stack([s * 100.0, np.zeros(n), np.zeros(n)], 1)
    psi = np.linspace(0.0, np.pi / 2, n)
    arc = np.stack([100.0 + 150.0 * np.sin(psi), 150.0 - 150.0 * np.cos(psi), np.zeros(n)], 1)
    out = np.stack([np.full(n, 250.0), 150.0 + s * 100.0, np.zeros(n)], 1)
    pts = np.vstack([leg, arc[1:], out[1:]])
    tan = np.gradient(pts, axis=0)
    return pts, tan / np.linalg.norm(tan, axis=1, keepdims=True)


def test_the_guide_potential_rises_along_the_guide_and_is_zero_at_its_end():
    pts, tan = _arc_guide()
    guide = guide_array(pts)
    p = shaping_params(RewardConfig(guide="route"), 20.0, 100.0)
    sigma = np.zeros(1)
    phis = []
    for i in range(0, len(pts), 5):  # about 2.5 mm a step, inside the projection window
        phi, sigma = guide_potentials(pts[i:i + 1], tan[i:i + 1], sigma, guide, tan[-1], p)
        phis.append(phi[0])
    phis.append(guide_potentials(pts[-1:], tan[-1:], sigma, guide, tan[-1], p)[0][0])
    # progress along the guide is worth w_goal per mm; the heading term stays below it
    total = guide[-1, 3]
    assert phis[0] == pytest.approx(-0.1 * total, abs=3.0)
    assert phis[-1] == pytest.approx(0.0, abs=1e-6)
    assert np.all(np.diff(phis[:-1]) > -0.5)  # the look-ahead chord on the arc
    assert phis[-1] - phis[0] > 0.09 * total


def test_leaving_the_guide_costs_as_much_as_progress_pays():
    pts, tan = _arc_guide()
    guide = guide_array(pts)
    p = shaping_params(RewardConfig(guide="route", stage_bonus=False), 20.0, 100.0)
    here, sigma = pts[50:51], np.array([40.0])
    on = guide_potentials(here, tan[50:51], sigma, guide, tan[-1], p)[0][0]
    away = here + np.array([0, 0, 10.0])
    off = guide_potentials(away, tan[50:51], sigma, guide, tan[-1], p)[0][0]
    assert on - off == pytest.approx(0.1 * 10.0)


def test_a_guided_core_without_a_guide_uses_the_approach_potential():
    guided = BatchedRoutingCore("simple", "S-1", 4, config=GUIDED)
    plain = BatchedRoutingCore("simple", "S-1", 4, config=EnvConfig(
        reward=RewardConfig(guide="none")))  # fmt: skip
    assert guided.obs_dim == plain.obs_dim
    actions = np.random.default_rng(0).uniform(-1, 1, (4, 4))
    guided.reset(), plain.reset()
    np.testing.assert_array_equal(guided.step(actions)[1], plain.step(actions)[1])


def test_policies_stored_before_the_guide_are_read_without_it():
    stored = EnvConfig(reward=RewardConfig(guide="none", timeout_fails=False)).model_dump()
    for key in ("guide", "timeout_fails"):
        del stored["reward"][key]
    cfg = EnvConfig.from_stored(stored)
    assert cfg.reward.guide == "none" and not cfg.reward.timeout_fails
    assert EnvConfig().reward.guide == "route" and EnvConfig().reward.timeout_fails


def _straight_guide(task: RoutingTask) -> np.ndarray:
    t0 = task.start_frame[0]
    return task.start_position + np.linspace(0.0, 400.0, 201)[:, None] * t0


def test_the_guide_observation_shows_the_look_ahead_points_in_the_pipe_frame():
    scene = load_scene("simple")
    task = RoutingTask.from_scene(scene, "S-1")
    core = BatchedRoutingCore(scene, "S-1", 2, config=GUIDED, guide=_straight_guide(task))
    obs = core.reset()
    block = obs[:, core.layout.slices()["guide"]].reshape(2, -1, 3)
    assert block.shape[1] == GUIDED.guide_points
    # the guide runs straight ahead: every look-ahead point is (1, 0, 0) in (T, N, B)
    np.testing.assert_allclose(block, np.tile([1.0, 0.0, 0.0], (2, 3, 1)), atol=1e-6)
    assert core.obs_dim == core.layout.base_dim + 3 * GUIDED.guide_points
    straight = np.tile([-1.0, -1.0, 0.0, 0.0], (2, 1))  # shortest straight step
    obs, *_ = core.step(straight)
    assert np.all(np.isfinite(obs))
    assert np.all(obs >= core.obs_low) and np.all(obs <= core.obs_high)


def test_the_horizon_grows_with_the_guide():
    task = RoutingTask.from_scene(load_scene("simple"), "S-1")
    cfg = EnvConfig()
    short = horizon_steps(task, cfg, 100.0)
    long = horizon_steps(task, cfg, 3000.0)
    assert short == horizon_steps(task, cfg) >= MIN_HORIZON_STEPS
    assert long >= cfg.horizon_factor * 2.0 * 3000.0 / cfg.s_max_mm > short


def test_running_out_of_steps_is_a_failure_when_configured():
    reward = RewardConfig(timeout_fails=True, r_fail=7.0, w_len=0.0)
    core = BatchedRoutingCore("simple", "S-1", 3, config=EnvConfig(reward=reward, max_steps=2))
    core.reset()
    straight = np.tile([-1.0, -1.0, 0.0, 0.0], (3, 1))
    core.step(straight)
    _, reward_2, terminated, truncated, info = core.step(straight)
    assert terminated.all() and not truncated.any() and not info["success"].any()
    phi_gain = reward_2 + 7.0
    assert np.all(np.abs(phi_gain) < 1.0)  # one 1 mm step of shaping, then r_fail


def test_guide_starts_put_training_rows_on_the_guide_and_evaluations_at_the_port():
    scene = load_scene("simple")
    task = RoutingTask.from_scene(scene, "S-1")
    guide = _straight_guide(task)
    cfg = GUIDED.model_copy(update={"guide_starts": 0.5, "max_steps": 1})
    core = BatchedRoutingCore(scene, "S-1", 400, config=cfg, guide=guide, seed=3)
    first = core.reset()
    assert np.allclose(core.position, task.start_position)  # reset: every row at the port
    straight = np.tile([-1.0, -1.0, 0.0, 0.0], (400, 1))
    obs, *_ = core.step(straight)  # the horizon of 1 ends every row: autoreset
    moved = ~np.all(np.isclose(core.position, task.start_position), axis=1)
    assert 0.35 < moved.mean() < 0.65
    along = (core.position[moved] - task.start_position) @ task.start_frame[0]
    assert np.all((along >= 0.0) & (along <= 400.0))
    np.testing.assert_allclose(core.frame[moved, 0], np.tile(task.start_frame[0], (moved.sum(), 1)),
                               atol=1e-9)  # fmt: skip
    assert np.array_equal(obs[~moved], first[~moved])
    recording = BatchedRoutingCore(scene, "S-1", 50, guide=guide, seed=3,
                                   config=cfg.model_copy(update={"record_episodes": True}))
    recording.reset()
    recording.step(np.tile([-1.0, -1.0, 0.0, 0.0], (50, 1)))
    assert np.allclose(recording.position, task.start_position)


def test_info_reports_each_step_s_length_in_units_of_s_max():
    core = BatchedRoutingCore("simple", "S-1", 2)
    core.reset()
    actions = np.array([[-1.0, -1.0, 0.0, 0.0], [1.0, -1.0, 0.0, 0.0]])
    *_, info = core.step(actions)
    cfg = core.config
    np.testing.assert_allclose(info["duration"], [cfg.ds_min_mm / cfg.s_max_mm, 1.0])
