"""Reward terms of Eq. (25)-(36) on hand-made arrays."""

import math

import numpy as np
import pytest

from fpro.env.config import EnvConfig, RewardConfig
from fpro.env.reward import (
    ALIGNMENT,
    NAVIGATION,
    SHOOTING,
    STARTUP,
    TERMS,
    alignment_loss,
    angle_between,
    cross3,
    manuf_violation,
    reward_params,
    segment_reward,
)
from fpro.manufacturing.feasible import eq11_ok

R_MIN = 100.0
S_MAX = 20.0
COL = {name: i for i, name in enumerate(TERMS)}


def score(
    pos_old,
    tan_old,
    pos_new,
    tan_new,
    ds,
    stage,
    r_tar,
    t_tar,
    *,
    cfg=None,
    hit=None,
    kappa=None,
    tau=None,
    n=20,
):
    """Run the kernel on rows given as lists."""
    pos_old, tan_old, pos_new, tan_new = (
        np.atleast_2d(np.asarray(x, float)) for x in (pos_old, tan_old, pos_new, tan_new)
    )
    b = pos_old.shape[0]
    hit = np.zeros((b, n), bool) if hit is None else np.asarray(hit)
    kappa = np.zeros((b, n)) if kappa is None else np.asarray(kappa, float)
    tau = np.zeros((b, n)) if tau is None else np.asarray(tau, float)
    p = reward_params(cfg or RewardConfig(preset="paper"), S_MAX, R_MIN)
    return segment_reward(
        pos_old,
        tan_old,
        pos_new,
        tan_new,
        np.atleast_1d(np.asarray(ds, float)),
        hit,
        kappa,
        tau,
        np.atleast_1d(np.asarray(stage, np.int8)),
        np.asarray(r_tar, float),
        np.asarray(t_tar, float),
        p,
    )


X = [1.0, 0.0, 0.0]
Y = [0.0, 1.0, 0.0]


def test_straight_at_target_gives_r_dist_equal_to_ds():
    reward, terms, stage, *_ = score([0, 0, 0], X, [20, 0, 0], X, 20.0, NAVIGATION, [500, 0, 0], X)
    cfg = RewardConfig(preset="paper")
    assert terms[0, COL["r_dist"]] == pytest.approx(20.0, abs=1e-12)
    assert terms[0, COL["r_len"]] == -20.0
    assert terms[0, COL["r_angle"]] == 0.0
    assert reward[0] == pytest.approx(20.0 * (cfg.w_dist - cfg.w_len), rel=1e-12)
    assert stage[0] == NAVIGATION


def test_moving_away_and_turning_away_are_penalised():
    # from heading at the target to heading 90 degrees off, moving away by 20 mm
    reward, terms, *_ = score([0, 0, 0], X, [-20, 0, 0], Y, 20.0, NAVIGATION, [500, 0, 0], X)
    assert terms[0, COL["r_dist"]] == pytest.approx(-20.0)
    assert terms[0, COL["r_angle"]] == pytest.approx(-90.0)
    assert reward[0] < 0


def test_first_step_leaves_startup():
    *_, stage, _, _, _, _ = score([0, 0, 0], X, [20, 0, 0], X, 20.0, STARTUP, [900, 0, 0], X)
    assert stage[0] == NAVIGATION


def test_obstacle_and_manufacturing_fractions():
    hit = np.zeros((1, 20), bool)
    hit[0, :5] = True
    kappa = np.full((1, 20), 0.01)
    tau = np.zeros((1, 20))
    tau[0, :4] = 0.004  # R0 = 0.01 / (1e-4 + 1.6e-5) = 86 mm < R_min
    _, terms, _, _, n_coll, n_manuf, _ = score(
        [0, 0, 0], X, [20, 0, 0], X, 20.0, NAVIGATION, [500, 0, 0], X, hit=hit, kappa=kappa, tau=tau
    )
    assert terms[0, COL["r_obs"]] == pytest.approx(-0.25)
    assert terms[0, COL["r_manuf"]] == pytest.approx(-0.2)
    assert (n_coll[0], n_manuf[0]) == (5, 4)


def test_manuf_indicator_matches_eq11_and_straight_points_pass():
    rng = np.random.default_rng(0)
    kappa = rng.uniform(0, 0.01, (8, 50))
    tau = rng.uniform(-0.005, 0.005, (8, 50))
    kappa[0, :3], tau[0, :3] = 0.0, 0.0  # straight
    kappa[1, :3], tau[1, :3] = 0.0, 0.001  # R0 = 0
    kappa[2, :3], tau[2, :3] = 0.01, 0.0  # R0 = R_min exactly
    expected = ~eq11_ok(kappa, tau, R_MIN)
    assert np.array_equal(manuf_violation(kappa, tau, R_MIN), expected)
    assert not expected[0, :3].any() and expected[1, :3].all() and not expected[2, :3].any()
    pos = np.zeros((8, 3))
    tan = np.tile(X, (8, 1))
    moved = pos + np.array([10.0, 0, 0])
    *_, n_manuf, _ = score(
        pos,
        tan,
        moved,
        tan,
        np.full(8, 10.0),
        np.ones(8),
        [500, 0, 0],
        X,
        kappa=kappa,
        tau=tau,
        n=50,
    )
    assert np.array_equal(n_manuf, expected.sum(axis=1))


def test_alignment_loss_known_poses():
    r_tar, t_tar = np.array([0.0, 0.0, 0.0]), np.array(X)
    # on the target line, aligned: zero
    assert alignment_loss([-50, 0, 0], X, r_tar, t_tar, S_MAX) == pytest.approx(0.0, abs=1e-15)
    # 10 mm off the line, tangent at 90 degrees: (0.5 + 10/20) / 2 = 0.5
    assert alignment_loss([-50, 10, 0], Y, r_tar, t_tar, S_MAX) == pytest.approx(0.5)
    # opposite tangent, on the line: l_angle = 1
    assert alignment_loss([-50, 0, 0], [-1, 0, 0], r_tar, t_tar, S_MAX) == pytest.approx(0.5)
    # a non-unit T_tar gives the same value (Eq. 33-34 divide by its norm)
    assert alignment_loss([-50, 10, 0], Y, r_tar, 3 * t_tar, S_MAX) == pytest.approx(0.5)
    assert angle_between(X, [1, 1, 0]) == pytest.approx(math.pi / 4)


def test_entering_alignment_pays_the_bonus_once():
    cfg = RewardConfig(preset="paper")
    r_tar = [0.0, 0.0, 0.0]
    # 210 mm -> 190 mm away, laterally 30 mm off the target line: enters alignment only
    args = ([-210, 30, 0], X, [-190, 30, 0], X, 20.0)
    _r1, t1, s1, _l1, *_ = score(*args, NAVIGATION, r_tar, X)
    assert s1[0] == ALIGNMENT
    assert t1[0, COL["r_bonus"]] == cfg.r_bonus
    assert t1[0, COL["r_align"]] == 0.0  # the entering step earns no shaping
    # the next step starts in alignment: no bonus, w_align times the l_align decrease
    _r2, t2, s2, l2, *_ = score([-190, 30, 0], X, [-170, 20, 0], X, 20.0, ALIGNMENT, r_tar, X)
    l_old = alignment_loss([-190, 30, 0], X, r_tar, X, S_MAX)
    assert s2[0] == ALIGNMENT
    assert t2[0, COL["r_bonus"]] == 0.0
    assert t2[0, COL["r_align"]] == pytest.approx(cfg.w_align * (l_old - l2[0]), rel=1e-12)
    assert l2[0] < l_old


def test_shooting_stage_uses_w_shoot_and_completion_needs_target_ahead():
    cfg = RewardConfig(preset="paper")
    r_tar, t_tar = [0.0, 0.0, 0.0], X
    # in alignment, to 1 mm off the line and aligned: l_align = 0.025 < eps_shoot and
    # < eps_final: shooting bonus once, and completion because the port is ahead
    _r, terms, stage, l_new, *_, complete = score(
        [-60, 3, 0], X, [-40, 1, 0], X, 20.0, ALIGNMENT, r_tar, t_tar
    )
    assert stage[0] == SHOOTING
    assert terms[0, COL["r_bonus"]] == cfg.r_bonus
    assert l_new[0] == pytest.approx(0.025)
    assert complete[0]
    # a step that starts in shooting is shaped with w_shoot
    _, terms, stage, l_new, *_, complete = score(
        [-60, 3, 0], X, [-40, 2, 0], X, 20.0, SHOOTING, r_tar, t_tar
    )
    l_old = alignment_loss([-60, 3, 0], X, r_tar, t_tar, S_MAX)
    assert terms[0, COL["r_align"]] == pytest.approx(cfg.w_shoot * (l_old - l_new[0]))
    assert terms[0, COL["r_bonus"]] == 0.0
    assert stage[0] == SHOOTING and not complete[0]  # l_align = 0.05 is not below eps_final
    # past the port (target behind the end): no completion
    *_, complete = score([20, 1, 0], X, [40, 0.5, 0], X, 20.0, SHOOTING, r_tar, t_tar)
    assert not complete[0]


def test_far_on_the_target_line_does_not_skip_alignment():
    # aligned with the target line but 500 mm away: still navigation, no completion
    *_, stage, l_new, _, _, complete = score(
        [-520, 0, 0], X, [-500, 0, 0], X, 20.0, NAVIGATION, [0, 0, 0], X
    )
    assert l_new[0] == pytest.approx(0.0, abs=1e-15)
    assert stage[0] == NAVIGATION and not complete[0]


def test_stage_bonus_switch_removes_r_s_but_keeps_stages():
    cfg = RewardConfig(preset="paper", stage_bonus=False)
    reward, terms, stage, *_ = score(
        [-60, 3, 0], X, [-40, 1, 0], X, 20.0, NAVIGATION, [0, 0, 0], X, cfg=cfg
    )
    assert stage[0] == SHOOTING  # alignment and shooting entered in one step
    assert terms[0, COL["r_bonus"]] == 0.0 and terms[0, COL["r_align"]] == 0.0
    objective = sum(
        getattr(cfg, w) * terms[0, COL[t]]
        for w, t in (
            ("w_dist", "r_dist"),
            ("w_angle", "r_angle"),
            ("w_len", "r_len"),
            ("w_obs", "r_obs"),
            ("w_manuf", "r_manuf"),
        )
    )
    assert reward[0] == pytest.approx(objective)
    both = RewardConfig(preset="paper")
    _, terms, *_ = score([-60, 3, 0], X, [-40, 1, 0], X, 20.0, NAVIGATION, [0, 0, 0], X, cfg=both)
    assert terms[0, COL["r_bonus"]] == 2 * both.r_bonus


def test_rows_are_independent():
    rng = np.random.default_rng(3)
    b = 16
    pos_old = rng.normal(0, 100, (b, 3))
    tan_old = rng.normal(size=(b, 3))
    tan_old /= np.linalg.norm(tan_old, axis=1, keepdims=True)
    pos_new = pos_old + 15 * tan_old
    tan_new = tan_old + rng.normal(0, 0.1, (b, 3))
    tan_new /= np.linalg.norm(tan_new, axis=1, keepdims=True)
    stage = rng.integers(0, 4, b)
    hit = rng.random((b, 20)) < 0.2
    full = score(
        pos_old, tan_old, pos_new, tan_new, np.full(b, 15.0), stage, [50, 0, 0], Y, hit=hit
    )
    for i in range(b):
        one = score(
            pos_old[i],
            tan_old[i],
            pos_new[i],
            tan_new[i],
            15.0,
            stage[i],
            [50, 0, 0],
            Y,
            hit=hit[i : i + 1],
        )
        for a, c in zip(full, one, strict=True):
            assert np.array_equal(a[i], c[0])


def test_config_validation_and_yaml(tmp_path):
    from fpro.errors import InputError

    with pytest.raises(InputError, match="eps_final"):
        EnvConfig.from_dict({"reward": {"eps_final": 0.2}})
    bad = tmp_path / "env.yaml"
    bad.write_text("s_max_mm: -3\n")
    with pytest.raises(InputError) as err:
        EnvConfig.from_yaml(bad)
    assert "s_max_mm" in str(err.value) and "env.yaml" in str(err.value)
    good = tmp_path / "ok.yaml"
    good.write_text("n_samples: 10\nreward:\n  stage_bonus: false\n")
    cfg = EnvConfig.from_yaml(good)
    assert cfg.n_samples == 10 and not cfg.reward.stage_bonus


def test_align_cap_makes_the_alignment_shaping_independent_of_the_entry():
    cfg = RewardConfig(preset="paper", align_cap=1.0)
    r_tar = [0.0, 0.0, 0.0]
    # enter alignment 10 mm off the target line (l_align = 0.25) ...
    _, t_in, s_in, l_in, *_ = score(
        [-210, 10, 0], X, [-190, 10, 0], X, 20.0, NAVIGATION, r_tar, X, cfg=cfg
    )
    assert s_in[0] == ALIGNMENT and l_in[0] == pytest.approx(0.25)
    assert t_in[0, COL["r_align"]] == pytest.approx(cfg.w_align * (1.0 - 0.25))
    # ... or 60 mm off (l_align = 1.5 > cap): no shaping on entry
    _, t_far, _, l_far, *_ = score(
        [-210, 60, 0], X, [-190, 60, 0], X, 20.0, NAVIGATION, r_tar, X, cfg=cfg
    )
    assert l_far[0] == pytest.approx(1.5) and t_far[0, COL["r_align"]] == 0.0
    _, t_mid, *_ = score([-190, 60, 0], X, [-170, 30, 0], X, 20.0, ALIGNMENT, r_tar, X, cfg=cfg)
    # l_align 1.5 -> 0.75 counts from the cap: w_align (1 - 0.75)
    assert t_mid[0, COL["r_align"]] == pytest.approx(cfg.w_align * 0.25)
    _, t_down, *_ = score([-170, 30, 0], X, [-150, 10, 0], X, 20.0, ALIGNMENT, r_tar, X, cfg=cfg)
    # from the far entry the shaping so far sums to w_align (1 - l), as from the near one
    total_far = t_far[0, COL["r_align"]] + t_mid[0, COL["r_align"]] + t_down[0, COL["r_align"]]
    assert total_far == pytest.approx(cfg.w_align * (1.0 - 0.25))


@pytest.mark.parametrize(("a", "b"), [((32, 3), (32, 3)), ((3,), (3,)), ((5, 4, 3), (4, 3))])
def test_cross3_is_numpys_cross_bit_for_bit(a, b):
    rng = np.random.default_rng(0)
    u, v = rng.normal(size=a) * 300.0, rng.normal(size=b)
    assert np.array_equal(cross3(u, v), np.cross(u, v))
