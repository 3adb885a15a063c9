"""Scenes, fields and a scripted steering policy for the environment tests."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numba
import numpy as np
import pytest

from fpro.env.config import EnvConfig, env_config_for_preset
from fpro.env.core import BatchedRoutingCore
from fpro.scene import load_field, scene_from_dict

#: An empty box: ports A -> B face each other on one line 500 mm apart; A -> G needs one
#: left turn of 90 degrees (planar); E starts 40 mm below the top wall pointing at it.
OPEN = {
    "name": "open",
    "bounds": {"min": [0, 0, 0], "max": [600, 400, 300]},
    "resolution": 10,
    "ports": [
        {"name": "A", "position": [50, 150, 150], "direction": [1, 0, 0]},
        {"name": "B", "position": [550, 150, 150], "direction": [-1, 0, 0]},
        {"name": "G", "position": [400, 350, 150], "direction": [0, -1, 0]},
        {"name": "E", "position": [300, 150, 260], "direction": [0, 0, 1]},
        # a port serves one pipe: the other tasks from A and into B get ports of their own
        {"name": "A2", "position": [50, 150, 150], "direction": [1, 0, 0]},
        {"name": "B2", "position": [550, 150, 150], "direction": [-1, 0, 0]},
    ],
    "pipes": [
        {"name": "line", "start": "A", "target": "B"},
        {"name": "turn", "start": "A2", "target": "G"},
        {"name": "wall", "start": "E", "target": "B2"},
    ],
}

#: The open box with a block on the A-B line near B: a straight route completes at
#: x = 370 mm, and its lead-out to B then runs through the block.
BLOCKED_LEAD_OUT = {
    **OPEN,
    "name": "blocked-lead-out",
    "obstacles": [{"type": "box", "position": [460, 150, 150], "size": [20, 40, 40]}],
}


@pytest.fixture(autouse=True)
def _one_numba_thread():
    """The machine's two cores are shared: one numba thread keeps small batches fast."""
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(before)


@pytest.fixture(scope="session")
def open_scene():
    return scene_from_dict(OPEN, file="open.yaml")


@pytest.fixture(scope="session")
def open_field(open_scene, tmp_path_factory):
    return load_field(open_scene, cache_dir=tmp_path_factory.mktemp("field"))


@pytest.fixture(scope="session")
def blocked_scene():
    return scene_from_dict(BLOCKED_LEAD_OUT, file="blocked.yaml")


@pytest.fixture(scope="session")
def blocked_field(blocked_scene, tmp_path_factory):
    return load_field(blocked_scene, cache_dir=tmp_path_factory.mktemp("field"))


@pytest.fixture(scope="session")
def simple_field():
    return load_field("simple")


def make_core(scene, field, task="line", num_envs=1, preset="paper", **cfg) -> BatchedRoutingCore:
    """A core on the ``preset`` environment (the paper's by default: most tests here pin
    Eq. 25-36) with the fields ``cfg`` replaced."""
    base = env_config_for_preset(preset).model_dump()
    reward = {**base.pop("reward"), **cfg.pop("reward", {})}
    config = EnvConfig.model_validate({**base, **cfg, "reward": reward})
    return BatchedRoutingCore(scene, task, num_envs, config, seed=0, field=field)


def straight_action(num_envs: int = 1) -> np.ndarray:
    """Full-length straight segments: ds = s_max, kappa = 0, tau = 0 (symmetric range)."""
    return np.tile(np.array([1.0, -1.0, 0.0, 0.0], np.float32), (num_envs, 1))


def steering_policy(core: BatchedRoutingCore, kappa_turn: float = 1 / 150) -> np.ndarray:
    """A planar scripted router: theta at t = 0 turns N towards T_tar, tau stays 0
    (kappa in its Eq. 20 range then never breaks Eq. 11). It goes straight until an arc of
    curvature ``kappa_turn`` would meet the target line tangentially, then bends with the
    curvature (1 - cos a) / e that does so from here (a: angle of T to T_tar, e: distance
    to the target line). Reads the core's state."""
    task = core.task
    k_lo, k_hi = task.limits.kappa_range
    r, frame = core.position, core.frame
    t, n, b = frame[:, 0], frame[:, 1], frame[:, 2]
    t_tar = task.target_tangent
    rel = task.target_position - r
    foot = rel - np.outer(rel @ t_tar, t_tar)  # from r to the nearest point of the line
    e = np.linalg.norm(foot, axis=1)
    cos_a = np.clip(t @ t_tar, -1.0, 1.0)
    need = (1.0 - cos_a) / np.maximum(e, 1e-9)
    first = core.t == 0
    # bend towards T_tar: at t = 0 theta turns N onto T_tar's part across T
    theta = np.where(first, np.arctan2(b @ t_tar, n @ t_tar), 0.0)
    toward = first | (n @ t_tar > 0)
    kappa = np.where(toward & (need >= kappa_turn), np.clip(need, k_lo, k_hi), k_lo)
    ones = np.ones(core.num_envs)
    a = np.stack([ones, 2 * (kappa - k_lo) / (k_hi - k_lo) - 1, 0 * ones, theta / math.pi], 1)
    return a.astype(np.float32)


@pytest.fixture(scope="session")
def tools() -> SimpleNamespace:
    """The helpers above for the test modules (importlib mode cannot import conftest)."""
    return SimpleNamespace(
        make_core=make_core, straight_action=straight_action, steering_policy=steering_policy
    )
