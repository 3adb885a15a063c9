"""The Cartesian routing MDP (SLPR / m-SLPR): contract, port closure, reward bookkeeping."""

from __future__ import annotations

import numpy as np
import pytest

from fpro.errors import InputError
from fpro.methods.cartesian.config import SplineRouterConfig
from fpro.methods.cartesian.core import SplineRoutingCore
from fpro.methods.cartesian.nurbs import NurbsCurve
from fpro.scene import load_field, load_scene


@pytest.fixture(scope="module")
def simple():
    scene = load_scene("simple")
    return scene, load_field(scene)


def make(simple, rows=8, **overrides):
    scene, field = simple
    return SplineRoutingCore(scene, "S-1", rows, SplineRouterConfig.slpr(**overrides), 0,
                             field=field)  # fmt: skip


def run_episode(core, actions):
    """Step one episode with actions (n_free, B, 4); returns the last step's outputs."""
    out = None
    for a in actions:
        out = core.step(a)
    return out


def test_same_step_autoreset_and_info_contract(simple):
    core = make(simple, rows=5)
    obs0 = core.reset()
    assert obs0.shape == (5, core.obs_dim) and obs0.dtype == np.float32
    rng = np.random.default_rng(0)
    k = core.config.n_free
    for t in range(k):
        obs, reward, term, trunc, info = core.step(rng.uniform(-1, 1, (5, 4)))
        assert reward.shape == (5,) and not trunc.any()
        assert term.all() == (t == k - 1) and not (term.any() and t < k - 1)
        for key in ("episode_return", "episode_length", "success", "l_align", "pl_mm", "stage",
                    "collided", "mvr_percent", "done", "final_obs"):  # fmt: skip
            assert len(info[key]) == 5
    # the finished rows were reset in the same step: obs is the first observation again,
    # final_obs the post-step one
    np.testing.assert_array_equal(obs, obs0)
    assert not np.allclose(info["final_obs"], obs0)
    assert np.all(info["episode_length"] == k) and np.all(core.t == 0)


def test_every_curve_meets_both_ports_in_position_and_direction(simple):
    core = make(simple, rows=6)
    task = core.task
    rng = np.random.default_rng(1)
    for _ in range(3):  # mid-episode curves are complete routes too
        core.step(rng.uniform(-1, 1, (6, 4)))
        for i in range(6):
            curve = core.curve(i)
            d = curve.derivatives(np.array(curve.domain), order=1)
            np.testing.assert_allclose(d[0, 0], task.start_position, atol=1e-9)
            np.testing.assert_allclose(d[0, 1], task.target_position, atol=1e-9)
            t = d[1] / np.linalg.norm(d[1], axis=1, keepdims=True)
            np.testing.assert_allclose(t[0], task.start_frame[0], atol=1e-12)
            np.testing.assert_allclose(t[1], task.target_tangent, atol=1e-12)
    assert np.all(core.ctrl >= task.bounds_lo) and np.all(core.ctrl <= task.bounds_hi)


def test_zero_actions_keep_the_straight_curve_which_collides_on_s1(simple):
    core = make(simple, rows=2)
    k = core.config.n_free
    _, _, _, _, info = run_episode(core, np.zeros((k, 2, 4)))
    np.testing.assert_allclose(info["episode_return"], 0.0, atol=1e-9)
    assert info["collided"].all() and not info["success"].any()
    span = np.linalg.norm(core.task.target_position - core.task.start_position)
    np.testing.assert_allclose(info["pl_mm"], span, rtol=1e-3)


def test_return_is_the_objective_change_of_the_final_curve(simple):
    """Sum of step rewards = Phi(final) - Phi(start curve) + bonus, with Phi recomputed
    independently on 0.5 mm arc-length samples of the recorded final curves."""
    core = make(simple, rows=16, samples_per_span=200, record_episodes=True)
    cfg, task, field = core.config, core.task, core.field
    rw = cfg.reward
    rng = np.random.default_rng(2)
    k = cfg.n_free
    run_episode(core, rng.uniform(-1, 1, (k, 16, 4)))
    episodes = core.pop_episodes()
    assert len(episodes) == 16

    def phi(curve):
        smp = curve.sample(0.5)
        ds = np.gradient(smp.s)
        hit = field.collides(smp.xyz, task.collision_radius)
        bad = smp.kappa > task.limits.kappa_range[1]
        return -(
            rw.w_len * smp.s[-1]
            + (rw.w_obs * (hit * ds).sum() + rw.w_manuf * (bad * ds).sum()) / rw.s_ref_mm
        )

    phi0 = phi(NurbsCurve(core._ctrl0, np.ones(core.n_ctrl), cfg.degree, core.knots))
    diffs = []
    for ep in episodes:
        expected = phi(ep.curve) - phi0 + rw.r_bonus * ep.success
        diffs.append(ep.episode_return - expected)
    assert np.abs(diffs).max() < 0.15
    assert any(ep.success for ep in episodes) and not all(ep.success for ep in episodes)


def test_eq11_penalises_a_superset_of_the_curvature_penalty(simple):
    """Eq. 11 (kappa^2 + tau^2 <= kappa / R_min) implies kappa <= 1/R_min, so for the same
    curves m-SLPR's constraint-breaking length is at least SLPR's."""
    scene, field = simple
    rng = np.random.default_rng(3)
    actions = rng.uniform(-1, 1, (8, 32, 4))
    fractions = []
    for constraint in ("max_curvature", "eq11"):
        cfg = SplineRouterConfig(degree=4, constraint=constraint)
        core = SplineRoutingCore(scene, "S-1", 32, cfg, 0, field=field)
        run_episode(core, actions[:4])
        fractions.append(core.stats.bad_fraction.copy())
    assert np.all(fractions[1] >= fractions[0] - 1e-12)
    assert np.any(fractions[1] > fractions[0] + 1e-3)


def test_weight_action_maps_geometrically(simple):
    core = make(simple, rows=3)
    a = np.zeros((3, 4))
    a[:, 3] = [-1.0, 0.0, 1.0]
    core.step(a)
    np.testing.assert_allclose(core.weights[:, 2], [0.5, 1.0, 2.0])
    np.testing.assert_allclose(core.weights[:, 3:], 1.0)


def test_bad_actions(simple):
    core = make(simple, rows=3)
    a = np.zeros((3, 4))
    a[1, 2] = np.nan
    _, _, _, _, info = core.step(a)
    assert info["invalid_action"].tolist() == [False, True, False]
    np.testing.assert_allclose(core.ctrl[1], core.ctrl[0])  # NaN read as 0
    with pytest.raises(InputError):
        core.step(np.zeros((2, 4)))
    with pytest.raises(InputError):
        SplineRoutingCore(simple[0], "nope", 1, field=simple[1])
