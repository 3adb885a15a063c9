"""The fpro reward preset: potential-based shaping, the feasible action map, the horizon."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fpro.env import BatchedRoutingCore, EnvConfig, RewardConfig
from fpro.env.config import env_config_for_preset
from fpro.env.shaping import potentials, shaped_reward, shaping_params
from fpro.env.task import MIN_HORIZON_STEPS, RoutingTask, horizon_steps
from fpro.manufacturing.feasible import eq11_ok
from fpro.scene import load_scene

R_MIN, S_MAX = 100.0, 20.0
R_TAR = np.array([500.0, 0.0, 0.0])
T_TAR = np.array([1.0, 0.0, 0.0])


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _shaping(states, cfg):
    """The shaping term of each transition of a sequence of (position, tangent) states."""
    p = shaping_params(cfg, S_MAX, R_MIN)
    pos = np.array([s[0] for s in states], float)
    tan = _unit([s[1] for s in states])
    n = len(states) - 1
    hit = np.zeros((n, 4), bool)
    zeros = np.zeros((n, 4))
    phi = potentials(pos, tan, R_TAR, T_TAR, p)
    _, terms, *_ = shaped_reward(phi[:-1], phi[1:], pos[1:], tan[1:], np.ones(n), hit,
                                 zeros, zeros, np.ones(n, np.int8), R_TAR, T_TAR, p)  # fmt: skip
    return terms[:, 0], phi


def _random_states(rng, n):
    return [(rng.uniform(-300, 700, 3), rng.normal(size=3)) for _ in range(n)]


def test_a_loop_of_states_earns_no_shaping():
    rng = np.random.default_rng(1)
    states = _random_states(rng, 12)
    states.append(states[0])  # back where it started
    shaping, _ = _shaping(states, RewardConfig(shaping_gamma=1.0))
    assert abs(shaping.sum()) < 1e-9
    assert np.abs(shaping).max() > 1.0  # the single steps are not trivially zero


def test_discounted_shaping_telescopes_to_the_end_potentials():
    rng = np.random.default_rng(2)
    gamma = 0.9
    shaping, phi = _shaping(_random_states(rng, 9), RewardConfig(shaping_gamma=gamma))
    discounted = sum(gamma**t * f for t, f in enumerate(shaping))
    assert discounted == pytest.approx(gamma ** len(shaping) * phi[-1] - phi[0], abs=1e-9)


def test_potential_is_zero_on_the_approach_segment_and_prefers_the_right_side():
    cfg = RewardConfig()
    p = shaping_params(cfg, S_MAX, R_MIN)
    on_segment = np.array([[450.0, 0, 0], [420.0, 0, 0]])
    phi_on = potentials(on_segment, np.tile(T_TAR, (2, 1)), R_TAR, T_TAR, p)
    np.testing.assert_allclose(phi_on, 0.0, atol=1e-12)
    # same distance to the port, behind it (aligned) against in front of it (facing it)
    behind = potentials(np.array([[300.0, 0, 0]]), T_TAR[None], R_TAR, T_TAR, p)[0]
    front = potentials(np.array([[700.0, 0, 0]]), -T_TAR[None], R_TAR, T_TAR, p)[0]
    assert behind > front + 10.0
    # an aligned arrival beats a sideways one at the same point
    side = potentials(np.array([[450.0, 0, 0]]), np.array([[0.0, 1, 0]]), R_TAR, T_TAR, p)[0]
    assert phi_on[0] > side + 0.1 * R_MIN * math.pi / 2 - 1e-9


def test_feasible_action_map_keeps_every_sample_inside_eq11():
    core = BatchedRoutingCore("simple", "S-1", 64, config=EnvConfig(record_episodes=True))
    rng = np.random.default_rng(3)
    core.reset()
    for _ in range(40):
        core.step(rng.uniform(-1, 1, (64, 4)))
    episodes = core.pop_episodes()
    assert episodes
    for ep in episodes:
        samples = ep.path.sample(0.5)
        assert eq11_ok(samples.kappa, samples.tau, R_MIN).all()
        assert ep.metrics["mvr_percent"] == 0.0
    # the paper's box map does break Eq. (11) for random actions
    box = BatchedRoutingCore("simple", "S-1", 64, config=env_config_for_preset("paper"))
    box.reset()
    worst = max(float(box.step(rng.uniform(-1, 1, (64, 4)))[4]["mvr_percent"].max())
                for _ in range(10))  # fmt: skip
    assert worst > 0.0


def test_horizon_grows_with_the_port_distance():
    scene = load_scene("aeroengine")
    cfg = EnvConfig()
    steps = {}
    for name in scene.tasks:
        task = RoutingTask.from_scene(scene, name)
        steps[name] = (np.linalg.norm(task.target_position - task.start_position),
                       horizon_steps(task, cfg))  # fmt: skip
    ordered = sorted(steps.values())
    assert [h for _, h in ordered] == sorted(h for _, h in ordered)
    assert ordered[-1][1] > ordered[0][1] >= MIN_HORIZON_STEPS
    # a 2 m pipe is reachable: the horizon times s_max covers twice its estimate
    far = RoutingTask.from_scene(scene, "Pipe-1")
    moved = far.start_position + np.array([2000.0, 0.0, 0.0])
    far = far.__class__(**{**far.__dict__, "target_position": moved})
    assert horizon_steps(far, cfg) * cfg.s_max_mm >= 2 * 2000
    assert horizon_steps(far, EnvConfig(max_steps=64)) == 64


def test_success_needs_the_end_angle():
    cfg = RewardConfig(eps_angle_deg=5.0)
    p = shaping_params(cfg, S_MAX, R_MIN)
    # on the target line, 1 mm off it, the tangent 4 deg or 8 deg off T_tar
    rows = []
    for deg in (4.0, 8.0):
        a = math.radians(deg)
        rows.append([math.cos(a), math.sin(a), 0.0])
    pos_new = np.array([[400.0, 1.0, 0.0]] * 2)
    ones = np.ones(2)
    zeros = np.zeros((2, 4))
    *_, complete = shaped_reward(ones, ones, pos_new, np.array(rows),
                                 ones * 10, zeros.astype(bool), zeros, zeros,
                                 np.ones(2, np.int8), R_TAR, T_TAR, p)  # fmt: skip
    assert complete.tolist() == [True, False]


def test_presets_fill_their_own_defaults():
    assert RewardConfig().preset == "fpro" and RewardConfig().r_fail == 10.0
    paper = RewardConfig(preset="paper")
    assert (paper.w_len, paper.r_fail) == (0.0175, 0.0)
    assert RewardConfig(preset="paper", r_fail=3.0).r_fail == 3.0
    env = env_config_for_preset("paper")
    assert (env.action_map, env.max_steps, env.reward.preset) == ("box", 64, "paper")


def test_terminated_episodes_return_minus_the_start_potential_with_zero_terminal():
    # only the shaping left: every route that ends (success or failure) earns -Phi(s_0)
    reward = RewardConfig(w_len=0, w_obs=0, w_manuf=0, r_fail=0, r_success=0,
                          terminal_potential="zero")  # fmt: skip
    core = BatchedRoutingCore("simple", "S-2", 128, config=EnvConfig(reward=reward), seed=0)
    task = core.task
    params = shaping_params(reward, core.config.s_max_mm, task.limits.R_min_mm)
    phi0 = potentials(task.start_position[None], task.start_frame[None, 0], task.target_position,
                      task.target_tangent, params)[0]  # fmt: skip
    rng = np.random.default_rng(4)
    core.reset()
    returns = []
    for _ in range(120):
        _, _, terminated, _, info = core.step(rng.uniform(-1, 1, (128, 4)))
        returns.extend(info["episode_return"][terminated])
    assert len(returns) > 50
    np.testing.assert_allclose(returns, -phi0, rtol=1e-9, atol=1e-9)
    assert phi0 < -10.0
