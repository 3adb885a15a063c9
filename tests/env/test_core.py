"""The batched core: episodes on hand-made trajectories, autoreset, batching, bad actions."""

import math

import numpy as np
import pytest

from fpro.env.config import RewardConfig
from fpro.env.reward import ALIGNMENT, NAVIGATION, SHOOTING, STARTUP, SUCCESS, TERMS
from fpro.errors import InputError

COL = {name: i for i, name in enumerate(TERMS)}


def run(core, policy, max_steps=200):
    """Step until row 0 finishes; returns the list of (reward, terms, info) per step."""
    out = []
    for _ in range(max_steps):
        _, reward, terminated, truncated, info = core.step(policy(core))
        out.append((reward.copy(), core.last_terms.copy(), info, terminated, truncated))
        if info["done"][0]:
            return out
    raise AssertionError("episode did not finish")


def test_straight_route_on_the_target_line_succeeds_with_the_closed_form_return(
    open_scene, open_field, tools
):
    core = tools.make_core(open_scene, open_field, "line", record_episodes=True)
    cfg = RewardConfig(preset="paper")
    steps = run(core, lambda c: tools.straight_action())
    # ports 500 mm apart: 16 steps of 20 mm reach d = 180 < eps_align; on the target line
    # l_align = 0, so alignment, shooting and completion come in that 16th step
    assert len(steps) == 16
    for reward, terms, info, *_ in steps[:-1]:
        assert terms[0, COL["r_dist"]] == pytest.approx(20.0, abs=1e-9)
        assert terms[0, COL["r_len"]] == pytest.approx(-20.0)
        assert terms[0, COL["r_bonus"]] == 0.0
        assert info["stage"][0] == NAVIGATION
        assert reward[0] == pytest.approx(20 * (cfg.w_dist - cfg.w_len), abs=1e-9)
    reward, terms, info, terminated, truncated = steps[-1]
    assert terms[0, COL["r_bonus"]] == 2 * cfg.r_bonus  # alignment and shooting, once each
    assert terminated[0] and not truncated[0]
    assert info["success"][0] and info["stage"][0] == SUCCESS and not info["collided"][0]
    # the lead-out's 180 mm count as r_dist and r_len of the last step
    assert terms[0, COL["r_dist"]] == pytest.approx(200.0, abs=1e-9)
    assert info["pl_mm"][0] == pytest.approx(500.0)
    assert info["episode_return"][0] == pytest.approx(500 * (cfg.w_dist - cfg.w_len) + 20)
    assert info["episode_length"][0] == 16
    (episode,) = core.pop_episodes()
    assert episode.lead_out_mm == pytest.approx(180.0)
    assert episode.metrics["end_position_error_mm"] == pytest.approx(0.0, abs=1e-9)
    assert episode.metrics["success"] and episode.metrics["cfi"]
    # autoreset: the row starts again at the start port
    assert core.t[0] == 0 and core.stage[0] == STARTUP
    np.testing.assert_array_equal(core.position[0], core.task.start_position)


def test_entering_alignment_pays_once_and_shooting_uses_w_shoot(open_scene, open_field, tools):
    """The planar scripted route to a port 90 degrees round: stages in order, each bonus
    once, the shaping weight of the stage a step starts in."""
    core = tools.make_core(open_scene, open_field, "turn")
    cfg = RewardConfig(preset="paper")
    steps = run(core, tools.steering_policy)
    stages = [int(info["stage"][0]) for _, _, info, _, _ in steps]
    assert stages == sorted(stages) and stages[-1] == SUCCESS
    bonus = np.array([s[1][0, COL["r_bonus"]] for s in steps])
    assert bonus.sum() == 2 * cfg.r_bonus
    entered = [i for i in range(1, len(stages)) if stages[i] != stages[i - 1]]
    assert all(bonus[i] > 0 for i in entered if stages[i] in (ALIGNMENT, SHOOTING))
    l_align = [float(s[2]["l_align"][0]) for s in steps]
    for i in range(1, len(steps)):
        expected = {ALIGNMENT: cfg.w_align, SHOOTING: cfg.w_shoot}.get(stages[i - 1], 0.0)
        if stages[i - 1] >= ALIGNMENT:
            got = steps[i][1][0, COL["r_align"]]
            assert got == pytest.approx(expected * (l_align[i - 1] - l_align[i]), abs=1e-9)
        else:
            assert steps[i][1][0, COL["r_align"]] == 0.0
    assert steps[-1][2]["success"][0]


def test_collision_terminates_by_default_and_is_only_penalised_when_configured(simple_field, tools):
    # S-1 of the simple scene: the straight line between the ports runs into a block
    core = tools.make_core("simple", simple_field, "S-1")
    steps = run(core, lambda c: tools.straight_action())
    *_, info, terminated, _ = steps[-1]
    assert terminated[0] and info["collided"][0] and info["collision"][0]
    assert not info["success"][0]
    assert steps[-1][1][0, COL["r_obs"]] < 0
    assert all(s[1][0, COL["r_obs"]] == 0 for s in steps[:-1])
    n_hit = len(steps)
    core = tools.make_core("simple", simple_field, "S-1", terminate_on_collision=False)
    steps = run(core, lambda c: tools.straight_action())
    assert len(steps) > n_hit  # goes on through the block
    assert steps[n_hit - 1][2]["collision"][0] and not steps[n_hit - 1][3][0]
    assert steps[-1][2]["collided"][0] and not steps[-1][2]["success"][0]


def test_leaving_the_bounds_ends_the_episode_as_failure(open_scene, open_field, tools):
    # port E sits 40 mm below the top wall and points at it
    core = tools.make_core(open_scene, open_field, "wall", terminate_on_collision=False)
    steps = run(core, lambda c: tools.straight_action())
    *_, info, terminated, truncated = steps[-1]
    assert terminated[0] and not truncated[0] and not info["success"][0]
    assert len(steps) == 3  # 20, 40 (at the wall), 60 mm: outside


def test_truncation_after_max_steps_with_final_obs(open_scene, open_field, tools):
    core = tools.make_core(open_scene, open_field, "line", max_steps=5)
    first = core.reset()
    short = np.array([[-1.0, -1.0, 0.0, 0.0]], np.float32)  # 1 mm straight steps
    for _ in range(5):
        obs, _, terminated, truncated, info = core.step(short)
    assert truncated[0] and not terminated[0] and info["done"][0]
    np.testing.assert_array_equal(obs, first)  # the new episode's first observation
    pos = info["final_obs"][0, :3]
    end = core.task.start_position + np.array([5.0, 0, 0])
    expected = (end - core._scale.centre) * core._scale.inv_half_extent
    np.testing.assert_allclose(pos, expected, atol=1e-6)
    assert info["pl_mm"][0] == pytest.approx(5.0)


def test_lead_out_through_an_obstacle_is_a_failure(blocked_scene, blocked_field, tools):
    core = tools.make_core(blocked_scene, blocked_field, "line", record_episodes=True)
    steps = run(core, lambda c: tools.straight_action())
    *_, info, terminated, _ = steps[-1]
    assert len(steps) == 16 and terminated[0]
    assert not info["success"][0] and info["collided"][0]
    assert info["stage"][0] == SHOOTING
    (episode,) = core.pop_episodes()
    assert not episode.metrics["cfi"] and not episode.metrics["success"]


def test_batched_step_equals_single_env_steps_row_by_row(open_scene, open_field, tools):
    b, n_steps = 6, 40
    rng = np.random.default_rng(7)
    actions = rng.uniform(-1, 1, (n_steps, b, 4)).astype(np.float32)
    actions[:, :, 0] = np.abs(actions[:, :, 0])  # long steps: some rows finish and reset
    batched = tools.make_core(open_scene, open_field, "turn", num_envs=b)
    singles = [tools.make_core(open_scene, open_field, "turn") for _ in range(b)]
    n_done = 0
    for k in range(n_steps):
        obs, rew, term, trunc, info = batched.step(actions[k])
        for i, single in enumerate(singles):
            o1, r1, te1, tr1, i1 = single.step(actions[k, i : i + 1])
            np.testing.assert_allclose(obs[i], o1[0], rtol=0, atol=1e-6)
            np.testing.assert_allclose(rew[i], r1[0], rtol=1e-12, atol=1e-12)
            assert (term[i], trunc[i]) == (te1[0], tr1[0])
            np.testing.assert_allclose(info["final_obs"][i], i1["final_obs"][0], atol=1e-6)
            for key in ("episode_return", "pl_mm", "l_align", "stage", "success"):
                np.testing.assert_allclose(info[key][i], i1[key][0], rtol=1e-12, atol=1e-12)
        n_done += int(info["done"].sum())
    assert n_done > 0


def test_nan_actions_are_replaced_flagged_and_leave_other_rows_alone(open_scene, open_field, tools):
    core = tools.make_core(open_scene, open_field, "turn", num_envs=3)
    clean = tools.make_core(open_scene, open_field, "turn", num_envs=3)
    rng = np.random.default_rng(1)
    for _ in range(10):
        a = rng.uniform(-1, 1, (3, 4)).astype(np.float32)
        bad = a.copy()
        bad[1] = [np.nan, np.inf, -np.inf, np.nan]
        zero = a.copy()
        zero[1] = 0.0  # every non-finite component becomes 0
        o, r, *_, info = core.step(bad)
        o2, r2, *_, info2 = clean.step(zero)
        assert info["invalid_action"].tolist() == [False, True, False]
        assert not info2["invalid_action"].any()
        assert np.all(np.isfinite(o)) and np.all(np.isfinite(r))
        np.testing.assert_array_equal(o, o2)
        np.testing.assert_array_equal(r, r2)


def test_nan_row_becomes_the_middle_of_the_range(open_scene, open_field, tools):
    core = tools.make_core(open_scene, open_field, "line")
    ds, kappa, tau, theta, invalid = core.scale_actions(np.full((1, 4), np.nan))
    k_lo, k_hi = core.task.limits.kappa_range
    assert invalid[0] and theta[0] == 0.0 and tau[0] == 0.0
    assert kappa[0] == pytest.approx(0.5 * (k_lo + k_hi))
    assert ds[0] == pytest.approx(0.5 * (core.config.ds_min_mm + core.config.s_max_mm))
    clipped = core.scale_actions(np.array([[5.0, -7.0, 3.0, 2.0]]))
    assert clipped[0][0] == core.config.s_max_mm and clipped[1][0] == k_lo
    assert clipped[3][0] == pytest.approx(math.pi) and not clipped[4][0]
    with pytest.raises(InputError, match="actions"):
        core.step(np.zeros((2, 4)))


def test_observation_layout_at_the_start(open_scene, open_field, tools):
    core = tools.make_core(open_scene, open_field, "turn")
    obs = core.reset()[0]
    sl = core.layout.slices()
    task = core.task
    lo, hi = task.bounds_lo, task.bounds_hi
    np.testing.assert_allclose(
        obs[sl["position"]], 2 * (task.start_position - lo) / (hi - lo) - 1, atol=1e-6
    )
    rays = open_field.ray_distances(
        task.start_position[None], core.ray_directions, core.config.ray_range_mm
    )[0]
    expected = np.minimum(rays / core.config.ray_range_mm, 1.0)
    np.testing.assert_allclose(obs[sl["rays"]], expected, atol=1e-6)
    assert obs[sl["kappa"]][0] == 0.0 and obs[sl["tau"]][0] == 0.0
    np.testing.assert_allclose(obs[sl["tangent"]], task.start_frame[0], atol=1e-7)
    np.testing.assert_allclose(obs[sl["normal"]], task.start_frame[1], atol=1e-7)
    np.testing.assert_allclose(
        obs[sl["tangent_error"]], task.target_tangent - task.start_frame[0], atol=1e-7
    )
    np.testing.assert_allclose(
        obs[sl["offset"]], (task.target_position - task.start_position) / 200.0, atol=1e-6
    )
    assert core.obs_dim == 17 + 26 == obs.shape[0]
    assert np.all(obs >= core.obs_low) and np.all(obs <= core.obs_high)


def test_start_frame_is_orthonormal_and_deterministic(open_scene, open_field, tools):
    from fpro.env.task import start_frame

    rng = np.random.default_rng(0)
    for t in rng.normal(size=(20, 3)):
        f = start_frame(t)
        np.testing.assert_allclose(f @ f.T, np.eye(3), atol=1e-14)
        np.testing.assert_allclose(f[0], t / np.linalg.norm(t), atol=1e-15)
        assert np.linalg.det(f) == pytest.approx(1.0)
        np.testing.assert_array_equal(f, start_frame(t))
    np.testing.assert_allclose(start_frame([1, 0, 0])[1], [0, 1, 0])


def test_theta_rotation_follows_the_geometry_convention():
    from fpro.env import kernels
    from fpro.env.task import start_frame
    from fpro.geometry.frenet import rotate_frame_about_tangent

    rng = np.random.default_rng(9)
    frames = np.stack([start_frame(v) for v in rng.normal(size=(6, 3))])
    theta = rng.uniform(-math.pi, math.pi, 6)
    t = np.array([0, 0, 3, 0, 1, 0])
    got, kept = frames.copy(), np.full(6, 7.0)
    kernels.rotate_start_frames(t, got, theta, kept)
    expected = np.where((t == 0)[:, None, None], rotate_frame_about_tangent(frames, theta), frames)
    np.testing.assert_allclose(got, expected, atol=1e-15)
    np.testing.assert_array_equal(kept, np.where(t == 0, theta, 7.0))


def test_optional_failure_charge_applies_once_at_a_failed_end(simple_field, tools):
    plain = run(tools.make_core("simple", simple_field, "S-1"), lambda c: tools.straight_action())
    core = tools.make_core("simple", simple_field, "S-1", reward={"r_fail": 5.0})
    charged = run(core, lambda c: tools.straight_action())
    assert len(plain) == len(charged)
    rewards = [(a[0][0], b[0][0]) for a, b in zip(plain, charged, strict=True)]
    assert all(x == y for x, y in rewards[:-1])
    assert rewards[-1][1] == pytest.approx(rewards[-1][0] - 5.0)
