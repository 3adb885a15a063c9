"""Frenet-Serret reconstruction (Eq. 12-13): closed forms, invariants, order, batching."""

import itertools

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from fpro.geometry.frenet import (
    advance_segments,
    integrate_profile,
    rotate_frame_about_tangent,
)
from fpro.geometry.hermite import hermite_eval


def random_frame(seed: int) -> np.ndarray:
    """A random right-handed orthonormal frame, rows T, N, B."""
    return Rotation.random(random_state=seed).as_matrix().T


def helix_reference(kappa, tau, s, position, frame):
    """Closed-form circular helix through ``position`` with frame ``frame`` at s = 0.

    In its own axes the helix is (a cos(s/c), a sin(s/c), b s/c) with radius
    a = kappa/(kappa^2+tau^2), pitch 2 pi b, b = tau/(kappa^2+tau^2), c = sqrt(a^2+b^2).
    """
    w2 = kappa**2 + tau**2
    a, b = kappa / w2, tau / w2
    c = np.sqrt(a * a + b * b)
    local = np.stack([a * np.cos(s / c), a * np.sin(s / c), b * s / c], axis=1)
    tangent = np.stack([-a / c * np.sin(s / c), a / c * np.cos(s / c), np.full_like(s, b / c)],
                       axis=1)
    frame_h = np.array([[0.0, a / c, b / c], [-1.0, 0.0, 0.0], [0.0, -b / c, a / c]])
    q = frame.T @ frame_h  # maps the helix's own start frame onto `frame`
    return position + (local - local[0]) @ q.T, tangent @ q.T


def orthonormality_error(frames: np.ndarray) -> float:
    gram = frames @ np.swapaxes(frames, -1, -2)
    return float(np.abs(gram - np.eye(3)).max())


@pytest.mark.parametrize(
    ("kappa", "tau"),
    [(0.01, 0.004), (0.01, -0.005), (0.002, 0.005), (0.01, 0.0), (0.0037, 0.0)],
)
@pytest.mark.parametrize("spacing", [1.0, 7.3])
def test_constant_profile_is_the_exact_helix_over_one_metre(kappa, tau, spacing):
    position, frame = np.array([120.0, -40.0, 310.0]), random_frame(3)
    s, xyz, frames, kap, tor = integrate_profile(
        [0.0, 400.0, 1000.0], [kappa] * 3, [tau] * 3, position, frame, spacing)
    ref_xyz, ref_t = helix_reference(kappa, tau, s, position, frame)
    assert s[-1] == 1000.0
    assert np.abs(xyz - ref_xyz).max() <= 1e-9
    assert np.abs(frames[:, 0] - ref_t).max() <= 1e-12
    np.testing.assert_array_equal(kap, kappa)
    np.testing.assert_array_equal(tor, tau)
    # the closed form's radius and pitch, read off the reconstructed curve
    w2 = kappa**2 + tau**2
    axis = frame.T @ np.array([tau, 0.0, kappa]) / np.sqrt(w2)  # Darboux direction = helix axis
    along = (xyz - position) @ axis
    rel = xyz - (position + kappa / w2 * frame[1])  # the axis passes R0 along N0 from r0
    radial = rel - np.outer(rel @ axis, axis)
    np.testing.assert_allclose(np.linalg.norm(radial, axis=1), kappa / w2, rtol=0, atol=1e-9)
    np.testing.assert_allclose(along, tau / np.sqrt(w2) * s, rtol=0, atol=1e-9)  # pitch 2 pi b


def test_straight_line():
    position, frame = np.array([1.0, 2.0, 3.0]), random_frame(5)
    s, xyz, frames, _, _ = integrate_profile([0.0, 1000.0], [0.0, 0.0], [0.0, 0.0], position,
                                             frame, 1.0)
    assert np.abs(xyz - (position + np.outer(s, frame[0]))).max() <= 1e-9
    assert np.abs(frames - frame).max() <= 1e-15


def varying_profile(n_seg: int = 6, seed: int = 0):
    rng = np.random.default_rng(seed)
    s = np.concatenate([[0.0], np.cumsum(rng.uniform(10.0, 30.0, n_seg))])
    return s, rng.uniform(0.0, 0.04, n_seg + 1), rng.uniform(-0.03, 0.03, n_seg + 1)


def test_frame_stays_orthonormal_over_10000_steps(capsys):
    rng = np.random.default_rng(7)
    s = np.arange(501) * 20.0  # 500 segments of 20 mm (s_max), 1 mm steps: a 10 m pipe
    kappa, tau = rng.uniform(0.0, 0.01, 501), rng.uniform(-0.005, 0.005, 501)
    errors = {}
    for method in ("magnus", "rk4"):
        _, _, frames, _, _ = integrate_profile(s, kappa, tau, np.zeros(3), random_frame(1), 1.0,
                                               method)
        assert frames.shape[0] == 10_001
        errors[method] = orthonormality_error(frames)
    with capsys.disabled():  # shown in every run: the RK4 drift is reported, not asserted
        print(f"\n[geometry] frame orthonormality error after 10000 steps: magnus "
              f"{errors['magnus']:.2e}, rk4 {errors['rk4']:.2e} (RK4 drift, not asserted)")
    assert errors["magnus"] <= 1e-12


def reference_solution(s_nodes, kappa, tau, position, frame):
    """End point by scipy's DOP853 at tight tolerance on Eq. (12), restarted at each node."""
    def rhs(s, y):
        k = hermite_eval(s_nodes, kappa, s)
        t = hermite_eval(s_nodes, tau, s)
        tt, nn, bb = y[3:6], y[6:9], y[9:12]
        return np.concatenate([tt, k * nn, -k * tt + t * bb, -t * nn])

    y = np.concatenate([position, frame.reshape(-1)])
    for a, b in itertools.pairwise(s_nodes):
        y = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=1e-13, atol=1e-13).y[:, -1]
    return y[:3], y[3:].reshape(3, 3)


@pytest.mark.parametrize("method", ["magnus", "rk4"])
def test_observed_order_of_convergence_is_four(method):
    s, kappa, tau = varying_profile()
    position, frame = np.array([5.0, -3.0, 2.0]), random_frame(2)
    ref_p, ref_f = reference_solution(s, kappa, tau, position, frame)
    steps = np.array([4.0, 2.0, 1.0, 0.5])
    errors = []
    for h in steps:
        _, xyz, frames, _, _ = integrate_profile(s, kappa, tau, position, frame, h, method)
        errors.append(max(np.abs(xyz[-1] - ref_p).max(), np.abs(frames[-1] - ref_f).max()))
    slope = np.polyfit(np.log(steps), np.log(errors), 1)[0]
    listed = ", ".join(f"{e:.1e}" for e in errors)
    print(f"\n{method}: end errors {listed} at h = {steps.tolist()} mm, order {slope:.2f}")
    assert 3.5 <= slope <= 4.6
    assert errors[-1] < 1e-6


def test_curvature_and_torsion_re_estimated_by_finite_differences():
    s_nodes = np.array([0.0, 30.0, 55.0, 90.0, 120.0])
    kappa = np.array([0.004, 0.009, 0.006, 0.01, 0.005])
    tau = np.array([0.0, 0.004, -0.005, 0.002, -0.001])
    h = 0.25
    s, xyz, _, kap, tor = integrate_profile(s_nodes, kappa, tau, np.zeros(3), random_frame(9), h)
    assert np.allclose(np.diff(s), h)
    d1 = (xyz[3:-1] - xyz[1:-3]) / (2 * h)
    d2 = (xyz[3:-1] - 2 * xyz[2:-2] + xyz[1:-3]) / h**2
    d3 = (xyz[4:] - 2 * xyz[3:-1] + 2 * xyz[1:-3] - xyz[:-4]) / (2 * h**3)
    cross = np.cross(d1, d2)
    speed = np.linalg.norm(d1, axis=1)
    kappa_fd = np.linalg.norm(cross, axis=1) / speed**3
    tau_fd = np.einsum("ij,ij->i", cross, d3) / np.einsum("ij,ij->i", cross, cross)
    assert np.abs(kappa_fd - kap[2:-2]).max() <= 1e-6
    assert np.abs(tau_fd - tor[2:-2]).max() <= 2e-5


def test_samples_include_every_node_and_respect_spacing():
    s_nodes, kappa, tau = varying_profile(5, seed=3)
    s, _, _, kap, tor = integrate_profile(s_nodes, kappa, tau, np.zeros(3), np.eye(3), 3.0)
    assert np.all(np.isin(s_nodes, s))
    assert np.diff(s).max() <= 3.0 + 1e-12 and np.all(np.diff(s) > 0)
    np.testing.assert_array_equal(kap[np.isin(s, s_nodes)], kappa)
    np.testing.assert_allclose(kap, hermite_eval(s_nodes, kappa, s), rtol=0, atol=1e-15)
    np.testing.assert_allclose(tor, hermite_eval(s_nodes, tau, s), rtol=0, atol=1e-15)


def test_max_step_refines_integration_not_output():
    s_nodes = np.array([0.0, 20.0, 45.0, 70.0, 100.0])
    _, kappa, tau = varying_profile(4, seed=4)
    coarse = integrate_profile(s_nodes, kappa, tau, np.zeros(3), np.eye(3), 5.0, max_step=0.25)
    fine = integrate_profile(s_nodes, kappa, tau, np.zeros(3), np.eye(3), 0.25)
    plain = integrate_profile(s_nodes, kappa, tau, np.zeros(3), np.eye(3), 5.0)
    np.testing.assert_array_equal(coarse[0], plain[0])
    np.testing.assert_allclose(coarse[0], fine[0][::20], rtol=0, atol=1e-12)
    np.testing.assert_allclose(coarse[1], fine[1][::20], rtol=0, atol=1e-12)
    assert np.abs(plain[1] - fine[1][::20]).max() > 1e3 * np.abs(coarse[1] - fine[1][::20]).max()


def random_batch(rows: int, seed: int = 11):
    rng = np.random.default_rng(seed)
    pos = rng.normal(scale=100.0, size=(rows, 3))
    frames = Rotation.random(rows, random_state=seed).as_matrix().transpose(0, 2, 1)
    k0, k1 = rng.uniform(0.0, 0.01, (2, rows))
    t0, t1 = rng.uniform(-0.005, 0.005, (2, rows))
    length = rng.uniform(0.5, 20.0, rows)
    return pos, frames, k0, k1, t0, t1, length


@pytest.mark.parametrize("method", ["magnus", "rk4"])
def test_batched_rows_equal_single_rows(method):
    args = random_batch(300)
    batch = advance_segments(*args, 64, method, parallel=True)
    for i in range(0, 300, 37):
        row = advance_segments(*(a[i:i + 1] for a in args), 64, method, parallel=False)
        np.testing.assert_array_equal(row.points[0], batch.points[i])
        np.testing.assert_array_equal(row.frames[0], batch.frames[i])
    np.testing.assert_array_equal(batch.points[:, -1], batch.position)
    np.testing.assert_array_equal(batch.frames[:, -1], batch.frame)
    lean = advance_segments(*args, 64, method, keep_samples=False)  # automatic: one thread
    assert lean.points is None and lean.frames is None
    np.testing.assert_array_equal(lean.position, batch.position)


def test_batch_profile_outputs():
    pos, frames, k0, k1, t0, t1, length = random_batch(5)
    res = advance_segments(pos, frames, k0, k1, t0, t1, length, 8)
    np.testing.assert_array_equal(res.s_local[:, -1], length)
    np.testing.assert_array_equal(res.kappa[:, 0], k0)
    np.testing.assert_array_equal(res.kappa[:, -1], k1)
    np.testing.assert_array_equal(res.tau[:, -1], t1)
    for i in range(5):
        np.testing.assert_allclose(res.kappa[i], hermite_eval([0, length[i]], [k0[i], k1[i]],
                                                              res.s_local[i]), atol=1e-15)
    np.testing.assert_array_equal(res.points[:, 0], pos)


def test_rk4_and_magnus_agree_to_high_order():
    args = random_batch(200, seed=12)
    diffs = []
    for n_sub in (5, 10, 20):
        a = advance_segments(*args, n_sub, "magnus", keep_samples=False)
        b = advance_segments(*args, n_sub, "rk4", keep_samples=False)
        diffs.append(np.abs(a.position - b.position).max())
    # ~1 mm steps over segments of 0.5-20 mm with the paper's kappa, tau ranges
    assert diffs[-1] <= 1e-6
    assert diffs[0] / diffs[-1] > 4.0**3.5  # both are 4th order: the gap shrinks ~h^4


def test_chained_segments_equal_integrate_profile():
    s_nodes, kappa, tau = varying_profile(5, seed=6)
    position, frame = np.array([0.0, 10.0, 0.0]), random_frame(4)
    s, xyz, frames, _, _ = integrate_profile(s_nodes, kappa, tau, position, frame, 2.0)
    p, f = position[None], frame[None]
    for i in range(len(s_nodes) - 1):
        length = s_nodes[i + 1] - s_nodes[i]
        res = advance_segments(p, f, kappa[i:i + 1], kappa[i + 1:i + 2], tau[i:i + 1],
                               tau[i + 1:i + 2], [length], int(np.ceil(length / 2.0)))
        p, f = res.position, res.frame
        k = np.flatnonzero(s == s_nodes[i + 1])[0]
        np.testing.assert_array_equal(p[0], xyz[k])
        np.testing.assert_array_equal(f[0], frames[k])


def test_zero_length_segment_leaves_the_pose():
    pos, frames, k0, k1, t0, t1, length = random_batch(3)
    length[1] = 0.0
    res = advance_segments(pos, frames, k0, k1, t0, t1, length, 4)
    np.testing.assert_array_equal(res.position[1], pos[1])
    np.testing.assert_array_equal(res.frame[1], frames[1])


def test_rotate_frame_about_tangent():
    frame = random_frame(8)
    theta = np.array([0.0, 0.4, -2.0, 2 * np.pi])
    out = rotate_frame_about_tangent(np.broadcast_to(frame, (4, 3, 3)), theta)
    assert out.shape == (4, 3, 3)
    np.testing.assert_array_equal(out[:, 0], np.broadcast_to(frame[0], (4, 3)))
    np.testing.assert_allclose(out[:, 1] @ frame[1], np.cos(theta), atol=1e-15)
    np.testing.assert_allclose(out[:, 1] @ frame[2], np.sin(theta), atol=1e-15)
    np.testing.assert_allclose(np.cross(out[:, 0], out[:, 1]), out[:, 2], atol=1e-15)
    np.testing.assert_allclose(out[3], frame, atol=1e-15)
    twice = rotate_frame_about_tangent(rotate_frame_about_tangent(frame, 0.3), 0.5)
    np.testing.assert_allclose(twice, rotate_frame_about_tangent(frame, 0.8), atol=1e-15)
    # one frame, many angles broadcasts too
    assert rotate_frame_about_tangent(frame, theta).shape == (4, 3, 3)


def test_bad_arguments_raise():
    args = random_batch(2)
    with pytest.raises(ValueError, match="method"):
        advance_segments(*args, 4, "euler")
    with pytest.raises(ValueError, match="n_sub"):
        advance_segments(*args, 0)
    with pytest.raises(ValueError, match="frame"):
        advance_segments(args[0], args[1][:1], *args[2:], 4)
    with pytest.raises(ValueError, match="spacing"):
        integrate_profile([0, 1], [0, 0], [0, 0], np.zeros(3), np.eye(3), 0.0)
