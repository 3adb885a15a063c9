"""The Stable-Baselines3 adapter: SB3's checks, DummyVecEnv equivalence, PPO learns."""

import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.env_checker import check_env as sb3_check_env
from stable_baselines3.common.vec_env import DummyVecEnv, VecCheckNan

from fpro.env.gym import FrenetRoutingEnv
from fpro.env.sb3 import SB3RoutingVecEnv, silent_logger


def test_sb3_env_checker_passes_on_the_single_env(open_scene, open_field):
    sb3_check_env(FrenetRoutingEnv(open_scene, "turn", field=open_field), warn=True)


def test_adapter_matches_dummy_vec_env_of_single_envs(open_scene, open_field):
    b = 4
    limits = {"max_steps": 3, "reward": {"timeout_fails": False}}  # truncations too
    ours = SB3RoutingVecEnv(open_scene, "wall", b, config=limits, field=open_field)
    ref = DummyVecEnv(
        [lambda: FrenetRoutingEnv(open_scene, "wall", limits, field=open_field)] * b
    )
    np.testing.assert_array_equal(ours.reset(), ref.reset())
    rng = np.random.default_rng(4)
    n_trunc = n_term = 0
    for _ in range(40):
        a = rng.uniform(-1, 1, (b, 4)).astype(np.float32)
        o1, r1, d1, i1 = ours.step(a)
        o2, r2, d2, i2 = ref.step(a)
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_allclose(r1, r2, rtol=1e-6)
        np.testing.assert_array_equal(d1, d2)
        for j in np.flatnonzero(d1):
            np.testing.assert_array_equal(
                i1[j]["terminal_observation"], i2[j]["terminal_observation"]
            )
            assert i1[j]["TimeLimit.truncated"] == i2[j].get("TimeLimit.truncated", False)
            n_trunc += i1[j]["TimeLimit.truncated"]
            n_term += not i1[j]["TimeLimit.truncated"]
            assert i1[j]["episode"]["l"] == i2[j]["episode_length"]
    assert n_trunc > 0 and n_term > 0


def test_vec_check_nan_and_vec_env_api(open_scene, open_field):
    venv = VecCheckNan(
        SB3RoutingVecEnv(open_scene, "turn", 8, field=open_field), raise_exception=True
    )
    venv.seed(3)
    venv.reset()
    rng = np.random.default_rng(0)
    for _ in range(30):
        venv.step(rng.uniform(-1, 1, (8, 4)).astype(np.float32))
    assert venv.get_attr("num_envs") == [8] * 8
    assert venv.env_is_wrapped(DummyVecEnv) == [False] * 8


def _mean_return(model, venv, n_episodes):
    obs = venv.reset()
    returns = []
    while len(returns) < n_episodes:
        action, _ = model.predict(obs, deterministic=False)
        obs, _, _, infos = venv.step(action)
        returns += [info["episode"]["r"] for info in infos if "episode" in info]
    return float(np.mean(returns[:n_episodes]))


@pytest.mark.slow
def test_sb3_ppo_improves_its_return_on_the_simple_scene(simple_field):
    torch.set_num_threads(1)
    train = SB3RoutingVecEnv("simple", "S-1", 32, seed=0, field=simple_field)
    evaluate = SB3RoutingVecEnv("simple", "S-1", 32, seed=1, field=simple_field)
    model = PPO(
        "MlpPolicy",
        train,
        n_steps=64,
        batch_size=512,
        n_epochs=5,
        learning_rate=1e-3,
        gamma=0.95,
        seed=0,
        device="cpu",
    )
    model.set_logger(silent_logger())
    model.set_random_seed(0)
    before = _mean_return(model, evaluate, 128)
    model.learn(30_000)
    model.set_random_seed(0)
    after = _mean_return(model, evaluate, 128)
    print(f"SB3 PPO on simple/S-1: mean return {before:.2f} -> {after:.2f} after 30k steps")
    assert after > before + 2.0
