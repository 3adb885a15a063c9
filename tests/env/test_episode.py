"""Finished episodes as PipePath plus metrics, recomputed independently."""

import math

import numpy as np
import pytest

from fpro.env.episode import path_metrics
from fpro.env.task import RoutingTask
from fpro.geometry.frenet import rotate_frame_about_tangent
from fpro.geometry.path import PipePath, StartPose


def test_episode_path_reintegrates_to_the_env_end_point(open_scene, open_field, tools):
    core = tools.make_core(open_scene, open_field, "turn", num_envs=4)
    rng = np.random.default_rng(5)
    for _ in range(12):
        a = rng.uniform(-1, 1, (4, 4)).astype(np.float32)
        a[:, 0] = 1.0
        a[:, 1] = np.minimum(a[:, 1], -0.5)  # gentle bends: no row finishes in 12 steps
        *_, info = core.step(a)
        assert not info["done"].any()
    for i in range(4):
        result = core.episode(i)
        path = result.path
        assert path.nodes_s.size == 13 and path.length == pytest.approx(core.node_s[i, 12])
        # the path's own 1 mm Magnus sampling ends where the env's 20 substeps ended
        np.testing.assert_allclose(path.end_position, core.position[i], atol=1e-8)
        np.testing.assert_allclose(path.end_frame, core.frame[i], atol=1e-9)
        np.testing.assert_allclose(
            path.start_frame, rotate_frame_about_tangent(core.task.start_frame, core.theta[i])
        )
        assert path.diameter == core.task.diameter and path.name == "turn"


def test_recorded_episodes_match_the_step_info(open_scene, open_field, tools):
    core = tools.make_core(open_scene, open_field, "turn", num_envs=8, record_episodes=True)
    rng = np.random.default_rng(2)
    infos = []
    for _ in range(70):
        a = rng.uniform(-1, 1, (8, 4)).astype(np.float32)
        *_, info = core.step(a)
        infos.extend(
            {k: info[k][i] for k in info if k != "final_obs"} for i in np.flatnonzero(info["done"])
        )
    episodes = core.pop_episodes()
    assert len(episodes) == len(infos) > 8
    for ep, info in zip(episodes, infos, strict=True):
        m = ep.metrics
        assert m["pl_mm"] == pytest.approx(info["pl_mm"])
        assert m["steps"] == info["episode_length"]
        assert m["return"] == pytest.approx(info["episode_return"])
        assert m["success"] == info["success"]
        assert m["l_align"] == pytest.approx(info["l_align"], rel=1e-6)  # 1 mm vs ds/N steps
        if info["collided"]:
            assert not m["cfi"]


def _independent_metrics(path, lead_out, scene, task):
    """The metrics from scratch: exact scene distances, the Eq. (7) radius, Eq. (32)-(34)."""
    s = path.resample(0.5)
    t_end = s.tangent[-1]
    n_lead = max(1, math.ceil(lead_out / 0.5)) if lead_out > 0 else 0
    lead = s.xyz[-1] + np.outer(np.arange(1, n_lead + 1) * (lead_out / max(n_lead, 1)), t_end)
    pts = np.concatenate([s.xyz, lead])
    clear = scene.exact_distance(pts) >= task.collision_radius
    with np.errstate(divide="ignore", invalid="ignore"):
        r0 = np.where(s.kappa**2 + s.tau**2 > 0, s.kappa / (s.kappa**2 + s.tau**2), np.inf)
    mvr = 100 * np.sum(r0 < task.limits.R_min_mm * (1 - 1e-9)) / len(pts)
    end = s.xyz[-1] + lead_out * t_end
    cos = np.dot(t_end, task.target_tangent)
    lateral = np.linalg.norm(np.cross(s.xyz[-1] - task.target_position, task.target_tangent))
    return {
        "pl_mm": s.s[-1] + lead_out,
        "cfi": bool(clear.all()),
        "mvr_percent": mvr,
        "l_align": 0.5 * (math.acos(np.clip(cos, -1, 1)) / math.pi + lateral / 20.0),
        "end_position_error_mm": float(np.linalg.norm(end - task.target_position)),
        "end_angle_error_deg": math.degrees(math.acos(np.clip(cos, -1, 1))),
    }


def test_scripted_route_metrics_recomputed_independently(open_scene, open_field, tools):
    core = tools.make_core(open_scene, open_field, "turn", record_episodes=True)
    for _ in range(64):
        *_, info = core.step(tools.steering_policy(core))
        if info["done"][0]:
            break
    (ep,) = core.pop_episodes()
    assert ep.metrics["success"] and ep.lead_out_mm > 0
    expected = _independent_metrics(ep.path, ep.lead_out_mm, open_scene, core.task)
    for key, value in expected.items():
        assert ep.metrics[key] == pytest.approx(value, rel=1e-6, abs=1e-6), key
    # a route that ends within eps_final: small but non-zero end errors before refinement
    assert 0 < ep.metrics["end_position_error_mm"] < 20
    assert 0 < ep.metrics["end_angle_error_deg"] < 18
    np.testing.assert_allclose(
        ep.end_position, ep.path.end_position + ep.lead_out_mm * ep.path.end_tangent
    )


def test_metrics_of_a_hand_built_twisted_straight_path(open_scene, open_field):
    """A straight pipe along the A-B line whose torsion rises from 0 (kappa = 0, so every
    point with tau != 0 has R0 = 0 < R_min, Eq. 7 and 11)."""
    task = RoutingTask.from_scene(open_scene, "line")
    path = PipePath(
        nodes_s=[0.0, 100.0, 200.0],
        nodes_kappa=[0.0, 0.0, 0.0],
        nodes_tau=[0.0, 0.004, 0.004],
        start=StartPose.from_frame(task.start_position, task.start_frame),
        diameter=25.0,
    )
    m = path_metrics(path, task, open_field, lead_out_mm=0.0, s_max_mm=20.0)
    assert m["pl_mm"] == 200.0 and m["cfi"]
    assert m["mvr_percent"] == pytest.approx(100 * 200 / 201)  # all 1 mm samples but s = 0
    assert m["end_position_error_mm"] == pytest.approx(300.0)
    assert m["end_angle_error_deg"] == pytest.approx(0.0, abs=1e-9)
    assert m["l_align"] == pytest.approx(0.0, abs=1e-12)
    with_lead = path_metrics(path, task, open_field, lead_out_mm=300.0, s_max_mm=20.0)
    assert with_lead["pl_mm"] == 500.0
    assert with_lead["end_position_error_mm"] == pytest.approx(0.0, abs=1e-9)
    assert with_lead["mvr_percent"] == pytest.approx(100 * 200 / 501)  # 300 straight samples


def test_collision_free_indicator_sees_the_obstacle(tools, simple_field):
    from fpro.scene import load_scene

    scene = load_scene("simple")
    core = tools.make_core(scene, simple_field, "S-1", record_episodes=True)
    for _ in range(64):
        *_, info = core.step(tools.straight_action())
        if info["done"][0]:
            break
    (ep,) = core.pop_episodes()
    assert not ep.metrics["cfi"]
    assert not _independent_metrics(ep.path, 0.0, scene, core.task)["cfi"]
