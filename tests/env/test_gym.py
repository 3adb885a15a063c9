"""Gymnasium fronts: env checker, registration, vector env against SyncVectorEnv, render."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import fpro.env
from fpro.env.gym import INFO_KEYS, FrenetRoutingEnv, FrenetRoutingVectorEnv


def test_check_env_passes_on_the_registered_env():
    env = gym.make(fpro.env.ENV_ID, scene="simple", pipe="S-1")
    assert isinstance(env.unwrapped, FrenetRoutingEnv)
    check_env(env.unwrapped)  # the checker asks for the unwrapped env
    env.close()


def test_single_env_episode_ends_with_its_last_observation(open_scene, open_field, tools):
    env = FrenetRoutingEnv(open_scene, "line", field=open_field)
    obs, info = env.reset(seed=0)
    assert obs.shape == env.observation_space.shape and info == {}
    core = tools.make_core(open_scene, open_field, "line", preset="fpro")
    action = tools.straight_action()[0]
    for _ in range(20):
        obs, reward, terminated, truncated, info = env.step(action)
        o, r, *_, i = core.step(action[None])
        if terminated or truncated:
            break
        np.testing.assert_array_equal(obs, o[0])
    assert terminated and info["success"] and info["stage"] == 4
    np.testing.assert_array_equal(obs, i["final_obs"][0])
    assert reward == pytest.approx(r[0])
    assert set(info) == set(INFO_KEYS)
    assert env.observation_space.contains(obs)


def test_vector_env_declares_same_step_and_matches_sync_vector_env(open_scene, open_field):
    b = 4
    venv = gym.make_vec(
        fpro.env.ENV_ID,
        num_envs=b,
        vectorization_mode="vector_entry_point",
        scene=open_scene,
        pipe="turn",
        field=open_field,
    )
    assert isinstance(venv, FrenetRoutingVectorEnv)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    sync = SyncVectorEnv(
        [lambda: FrenetRoutingEnv(open_scene, "turn", field=open_field)] * b,
        autoreset_mode=AutoresetMode.SAME_STEP,
    )
    o1, _ = venv.reset(seed=3)
    o2, _ = sync.reset(seed=3)
    np.testing.assert_array_equal(o1, o2)
    rng = np.random.default_rng(0)
    finished = 0
    for _ in range(60):
        a = rng.uniform(-1, 1, (b, 4)).astype(np.float32)
        a[:, 0] = np.abs(a[:, 0])
        r1 = venv.step(a)
        r2 = sync.step(a)
        for x, y in zip(r1[:4], r2[:4], strict=True):
            np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-12)
        i1, i2 = r1[4], r2[4]
        for key in INFO_KEYS:
            np.testing.assert_array_equal(i1[f"_{key}"], i2[f"_{key}"])
            m = i1[f"_{key}"]
            np.testing.assert_allclose(i1[key][m], i2[key][m], rtol=1e-12)
        assert ("final_obs" in i1) == ("final_obs" in i2)
        if "final_obs" in i1:
            np.testing.assert_array_equal(i1["_final_obs"], i2["_final_obs"])
            for j in np.flatnonzero(i1["_final_obs"]):
                np.testing.assert_array_equal(i1["final_obs"][j], i2["final_obs"][j])
                for key in INFO_KEYS:
                    assert i1["final_info"][key][j] == pytest.approx(i2["final_info"][key][j])
            finished += int(i1["_final_obs"].sum())
    assert finished > 0


def test_record_episode_statistics_reads_the_vector_env(open_scene, open_field):
    venv = FrenetRoutingVectorEnv(2, open_scene, "line", field=open_field)
    venv = gym.wrappers.vector.RecordEpisodeStatistics(venv)
    venv.reset(seed=0)
    a = np.tile([1.0, -1.0, 0.0, 0.0], (2, 1)).astype(np.float32)
    for _ in range(16):
        *_, infos = venv.step(a)
    assert infos["_episode"].all()
    np.testing.assert_allclose(infos["episode"]["r"], infos["final_info"]["episode_return"])
    # the fpro preset completes at once on the target line: a straight lead-out to the port
    assert infos["episode"]["l"].tolist() == [1, 1]


def test_render_draws_the_route(open_scene, open_field, tools):
    env = FrenetRoutingEnv(open_scene, "turn", field=open_field, render_mode="rgb_array")
    env.reset(seed=0)
    empty = env.render()
    assert empty.shape == (480, 640, 3) and empty.dtype == np.uint8
    core = env.core
    for _ in range(64):
        *_, terminated, truncated, _ = env.step(tools.steering_policy(core)[0])
        if terminated or truncated:
            break
    done = env.render()

    def route_pixels(img):  # the route is drawn in tab:blue
        return int(((img[..., 2] > 150) & (img[..., 0] < 100)).sum())

    assert route_pixels(done) > route_pixels(empty) + 200
    with pytest.warns(UserWarning, match="render_mode"):
        assert FrenetRoutingEnv(open_scene, "turn", field=open_field).render() is None


def test_bad_settings_are_one_line_errors(open_scene, open_field):
    from fpro.errors import InputError

    with pytest.raises(InputError, match="pipe"):
        FrenetRoutingEnv(open_scene, "nope", field=open_field)
    with pytest.raises(InputError, match="n_samples"):
        FrenetRoutingEnv(open_scene, "line", config={"n_samples": 0}, field=open_field)
    with pytest.raises(InputError, match="num_envs"):
        FrenetRoutingVectorEnv(0, open_scene, "line", field=open_field)
