"""Centre-line reconstruction from curvature and torsion: the IVP of Eq. (12)-(13).

Frames are arrays ``(..., 3, 3)`` whose ROWS are T, N, B (world coordinates). Between two
nodes kappa and tau follow the zero-slope Hermite cubic of Eq. (17)-(18).

Two integrators, both compiled with numba (the hot path of the routing environment):

* ``"rk4"``: the paper's classical Runge-Kutta 4 on the 12 unknowns (r, T, N, B) of Eq. (12).
* ``"magnus"``: a structure-preserving 4th-order Magnus step on the group SE(3). With
  ``G = [[T N B, r], [0, 1]]`` (T, N, B as columns), Eq. (12) reads ``G' = G X(s)`` with the
  body twist ``X = (omega, v)``, Darboux vector ``omega = (tau, 0, kappa)`` in (T, N, B)
  coordinates and ``v = e1`` (r' = T). Two Gauss points give
  ``Theta = h/2 (w1 + w2) + sqrt(3)/12 h^2 (w1 x w2)`` and
  ``U = h e1 + sqrt(3)/12 h^2 ((w1 - w2) x e1)``, and ``G <- G exp(Theta, U)`` with the
  closed-form SE(3) exponential (Rodrigues for the rotation, its left Jacobian for the
  translation). The frame is multiplied by exact rotations, so it stays orthonormal to
  rounding; for constant kappa, tau the commutators vanish and the step is the exact
  helix, position included (the chord of the helix in the local frame).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange
from numpy.typing import ArrayLike, NDArray

from fpro.geometry.hermite import check_nodes, hermite_basis, lerp

METHODS: tuple[str, ...] = ("magnus", "rk4")  # kernel codes 0, 1

_C1 = 0.5 - math.sqrt(3.0) / 6.0  # Gauss-Legendre points on [0, 1]
_C2 = 0.5 + math.sqrt(3.0) / 6.0
_S3_12 = math.sqrt(3.0) / 12.0  # commutator weight of the 4th-order Magnus expansion
_SERIES_PHI2 = 1e-2  # below |Theta|^2 = 0.01 the exp coefficients use their Taylor series
# rows * substeps from which the threaded kernel is used. Below it one thread is as fast
# per call, and on a shared 2-core machine (PPO's torch threads beside the environment)
# waiting threads only burn CPU: measured 7.8 ms of CPU per call at B = 1024 threaded
# under load, against 0.35 ms per 256 rows single-threaded.
PARALLEL_MIN_WORK = 65_536
# placeholders for the outputs a kernel call does not store (never written)
_NO_POINTS = np.empty((1, 1, 3))
_NO_FRAMES = np.empty((1, 1, 3, 3))
_NO_PROFILE = np.empty((1, 1))


# ----------------------------------------------------------------------------------------
# scalar kernels (3-vectors are tuples, so nothing is allocated inside the loops)


@njit(cache=True)
def _profile(ka, kb, ta, tb, inv_len, s):  # type: ignore[no-untyped-def]
    """kappa, tau at local arc length s of a zero-slope Hermite segment (Eq. 17-18)."""
    u = s * inv_len
    if u > 1.0:
        u = 1.0
    h = u * u * (3.0 - 2.0 * u)
    if h < 0.5:  # from the nearer node: exact node values and constant pieces (hermite.lerp)
        return ka + (kb - ka) * h, ta + (tb - ta) * h
    g = 1.0 - h
    return kb - (kb - ka) * g, tb - (tb - ta) * g


@njit(cache=True)
def _exp_coefficients(phi2):  # type: ignore[no-untyped-def]
    """sin(p)/p, (1 - cos p)/p^2, (p - sin p)/p^3 for p^2 = phi2, without cancellation."""
    if phi2 < _SERIES_PHI2:  # Taylor series in p^2, truncation < 3e-18 at the threshold
        x = phi2  # Horner with reciprocal factorials: no divisions on the hot path
        a = 1.0 + x * (-1.0 / 6.0 + x * (1.0 / 120.0 + x * (
            -1.0 / 5040.0 + x * (1.0 / 362880.0))))
        b = 0.5 + x * (-1.0 / 24.0 + x * (1.0 / 720.0 + x * (
            -1.0 / 40320.0 + x * (1.0 / 3628800.0))))
        c = 1.0 / 6.0 + x * (-1.0 / 120.0 + x * (1.0 / 5040.0 + x * (
            -1.0 / 362880.0 + x * (1.0 / 39916800.0))))
        return a, b, c
    phi = math.sqrt(phi2)
    sin_phi = math.sin(phi)
    half = math.sin(0.5 * phi)
    return sin_phi / phi, 2.0 * half * half / phi2, (phi - sin_phi) / (phi2 * phi)


@njit(cache=True)
def _magnus_step(p, t, n, b, ka, kb, ta, tb, inv_len, s, h):  # type: ignore[no-untyped-def]
    """One 4th-order Magnus step on SE(3) from local arc length s to s + h (module doc)."""
    k1, t1 = _profile(ka, kb, ta, tb, inv_len, s + _C1 * h)
    k2, t2 = _profile(ka, kb, ta, tb, inv_len, s + _C2 * h)
    hh = _S3_12 * h * h
    # Theta in (T, N, B) coordinates: w_i = (tau_i, 0, kappa_i), w1 x w2 = (0, k1 t2 - t1 k2, 0)
    x = 0.5 * h * (t1 + t2)
    y = hh * (k1 * t2 - t1 * k2)
    z = 0.5 * h * (k1 + k2)
    # U = (h, w, 0): (w1 - w2) x e1 = (0, k1 - k2, 0)
    w = hh * (k1 - k2)
    xx, yy, zz = x * x, y * y, z * z
    ca, cb, cc = _exp_coefficients(xx + yy + zz)
    # rotation exp(hat Theta) = I + a K + b K^2
    r00 = 1.0 - cb * (yy + zz)
    r11 = 1.0 - cb * (xx + zz)
    r22 = 1.0 - cb * (xx + yy)
    bxy, bxz, byz = cb * x * y, cb * x * z, cb * y * z
    r01, r10 = bxy - ca * z, bxy + ca * z
    r02, r20 = bxz + ca * y, bxz - ca * y
    r12, r21 = byz - ca * x, byz + ca * x
    # translation V U = U + b (Theta x U) + c Theta x (Theta x U)
    q0, q1, q2 = -z * w, z * h, x * w - y * h
    v0 = h + cb * q0 + cc * (y * q2 - z * q1)
    v1 = w + cb * q1 + cc * (z * q0 - x * q2)
    v2 = cb * q2 + cc * (x * q1 - y * q0)
    p_new = (
        p[0] + v0 * t[0] + v1 * n[0] + v2 * b[0],
        p[1] + v0 * t[1] + v1 * n[1] + v2 * b[1],
        p[2] + v0 * t[2] + v1 * n[2] + v2 * b[2],
    )
    # new rows: F_new[i] = sum_j R[j, i] F[j]
    t_new = (
        r00 * t[0] + r10 * n[0] + r20 * b[0],
        r00 * t[1] + r10 * n[1] + r20 * b[1],
        r00 * t[2] + r10 * n[2] + r20 * b[2],
    )
    n_new = (
        r01 * t[0] + r11 * n[0] + r21 * b[0],
        r01 * t[1] + r11 * n[1] + r21 * b[1],
        r01 * t[2] + r11 * n[2] + r21 * b[2],
    )
    b_new = (
        r02 * t[0] + r12 * n[0] + r22 * b[0],
        r02 * t[1] + r12 * n[1] + r22 * b[1],
        r02 * t[2] + r12 * n[2] + r22 * b[2],
    )
    return p_new, t_new, n_new, b_new


@njit(cache=True)
def _axpy(a, x, y):  # type: ignore[no-untyped-def]
    """y + a x for 3-tuples."""
    return (y[0] + a * x[0], y[1] + a * x[1], y[2] + a * x[2])


@njit(cache=True)
def _frenet_rhs(t, n, b, k, tau):  # type: ignore[no-untyped-def]
    """Right-hand side of Eq. (12): (T, kappa N, -kappa T + tau B, -tau N)."""
    dt = (k * n[0], k * n[1], k * n[2])
    dn = (tau * b[0] - k * t[0], tau * b[1] - k * t[1], tau * b[2] - k * t[2])
    db = (-tau * n[0], -tau * n[1], -tau * n[2])
    return t, dt, dn, db


@njit(cache=True)
def _rk4_combine(x, d1, d2, d3, d4, w):  # type: ignore[no-untyped-def]
    """x + w (d1 + 2 d2 + 2 d3 + d4) for 3-tuples."""
    return (
        x[0] + w * (d1[0] + 2.0 * d2[0] + 2.0 * d3[0] + d4[0]),
        x[1] + w * (d1[1] + 2.0 * d2[1] + 2.0 * d3[1] + d4[1]),
        x[2] + w * (d1[2] + 2.0 * d2[2] + 2.0 * d3[2] + d4[2]),
    )


@njit(cache=True)
def _rk4_step(p, t, n, b, ka, kb, ta, tb, inv_len, s, h):  # type: ignore[no-untyped-def]
    """One classical RK4 step of Eq. (12) from local arc length s to s + h."""
    k_a, t_a = _profile(ka, kb, ta, tb, inv_len, s)
    k_m, t_m = _profile(ka, kb, ta, tb, inv_len, s + 0.5 * h)
    k_b, t_b = _profile(ka, kb, ta, tb, inv_len, s + h)
    h2 = 0.5 * h
    d1 = _frenet_rhs(t, n, b, k_a, t_a)
    d2 = _frenet_rhs(_axpy(h2, d1[1], t), _axpy(h2, d1[2], n), _axpy(h2, d1[3], b), k_m, t_m)
    d3 = _frenet_rhs(_axpy(h2, d2[1], t), _axpy(h2, d2[2], n), _axpy(h2, d2[3], b), k_m, t_m)
    d4 = _frenet_rhs(_axpy(h, d3[1], t), _axpy(h, d3[2], n), _axpy(h, d3[3], b), k_b, t_b)
    w = h / 6.0
    return (
        _rk4_combine(p, d1[0], d2[0], d3[0], d4[0], w),
        _rk4_combine(t, d1[1], d2[1], d3[1], d4[1], w),
        _rk4_combine(n, d1[2], d2[2], d3[2], d4[2], w),
        _rk4_combine(b, d1[3], d2[3], d3[3], d4[3], w),
    )


@njit(cache=True)
def _store(i, j, p, t, n, b, pts, frs):  # type: ignore[no-untyped-def]
    for c in range(3):
        pts[i, j, c] = p[c]
        frs[i, j, 0, c] = t[c]
        frs[i, j, 1, c] = n[c]
        frs[i, j, 2, c] = b[c]


@njit(cache=True)
def _advance_row(  # type: ignore[no-untyped-def]
    i, method, pos, frm, k0, k1, t0, t1, length, s_begin, s_end, n_sub, keep, profile,
    out_pos, out_frm, pts, frs, s_out, k_out, t_out,
):
    """Integrate row i over local arc length [s_begin, s_end] of its segment in n_sub steps;
    store every state when ``keep`` and s, kappa, tau there when ``profile``."""
    p = (pos[i, 0], pos[i, 1], pos[i, 2])
    t = (frm[i, 0, 0], frm[i, 0, 1], frm[i, 0, 2])
    n = (frm[i, 1, 0], frm[i, 1, 1], frm[i, 1, 2])
    b = (frm[i, 2, 0], frm[i, 2, 1], frm[i, 2, 2])
    inv_len = 1.0 / length[i] if length[i] > 0.0 else 0.0
    ka, kb, ta, tb = k0[i], k1[i], t0[i], t1[i]
    sa, sb = s_begin[i], s_end[i]
    span = sb - sa
    if keep:
        _store(i, 0, p, t, n, b, pts, frs)
    s = sa
    for j in range(n_sub + 1):
        if profile:
            s_out[i, j] = s
            k_out[i, j], t_out[i, j] = _profile(ka, kb, ta, tb, inv_len, s)
        if j == n_sub:
            break
        s_next = sb if j + 1 == n_sub else sa + span * (j + 1) / n_sub
        # calling the steps here, not through a dispatching helper, measured ~10% faster
        if method == 0:
            p, t, n, b = _magnus_step(p, t, n, b, ka, kb, ta, tb, inv_len, s, s_next - s)
        else:
            p, t, n, b = _rk4_step(p, t, n, b, ka, kb, ta, tb, inv_len, s, s_next - s)
        s = s_next
        if keep:
            _store(i, j + 1, p, t, n, b, pts, frs)
    for c in range(3):
        out_pos[i, c] = p[c]
        out_frm[i, 0, c] = t[c]
        out_frm[i, 1, c] = n[c]
        out_frm[i, 2, c] = b[c]


@njit(cache=True)
def _advance_serial(  # type: ignore[no-untyped-def]
    method, pos, frm, k0, k1, t0, t1, length, s_begin, s_end, n_sub, keep, profile,
    out_pos, out_frm, pts, frs, s_out, k_out, t_out,
):
    for i in range(pos.shape[0]):
        _advance_row(i, method, pos, frm, k0, k1, t0, t1, length, s_begin, s_end, n_sub, keep,
                     profile, out_pos, out_frm, pts, frs, s_out, k_out, t_out)


@njit(cache=True, parallel=True)
def _advance_parallel(  # type: ignore[no-untyped-def]
    method, pos, frm, k0, k1, t0, t1, length, s_begin, s_end, n_sub, keep, profile,
    out_pos, out_frm, pts, frs, s_out, k_out, t_out,
):
    for i in prange(pos.shape[0]):
        _advance_row(i, method, pos, frm, k0, k1, t0, t1, length, s_begin, s_end, n_sub, keep,
                     profile, out_pos, out_frm, pts, frs, s_out, k_out, t_out)


@njit(cache=True)
def _integrate_path(  # type: ignore[no-untyped-def]
    method, s_nodes, k_nodes, t_nodes, n_sub, stride, pos, frm, pts, frs
):
    """Chain the segments of one path: n_sub[i] * stride steps on segment i, every
    stride-th state stored into pts/frs (the start included)."""
    p = (pos[0], pos[1], pos[2])
    t = (frm[0, 0], frm[0, 1], frm[0, 2])
    n = (frm[1, 0], frm[1, 1], frm[1, 2])
    b = (frm[2, 0], frm[2, 1], frm[2, 2])
    _store(0, 0, p, t, n, b, pts, frs)
    j_out = 0
    for seg in range(s_nodes.size - 1):
        length = s_nodes[seg + 1] - s_nodes[seg]
        inv_len = 1.0 / length
        ka, kb = k_nodes[seg], k_nodes[seg + 1]
        ta, tb = t_nodes[seg], t_nodes[seg + 1]
        m = n_sub[seg] * stride
        s = 0.0
        for j in range(m):
            s_next = length if j + 1 == m else length * (j + 1) / m
            if method == 0:
                p, t, n, b = _magnus_step(p, t, n, b, ka, kb, ta, tb, inv_len, s, s_next - s)
            else:
                p, t, n, b = _rk4_step(p, t, n, b, ka, kb, ta, tb, inv_len, s, s_next - s)
            s = s_next
            if (j + 1) % stride == 0:
                j_out += 1
                _store(0, j_out, p, t, n, b, pts, frs)


# ----------------------------------------------------------------------------------------
# public API


@dataclass(frozen=True)
class SegmentResult:
    """Result of :func:`advance_segments` (batch axis first).

    ``points``/``frames`` hold every substep including the start (None without samples);
    ``s_local``, ``kappa``, ``tau`` are the local arc length and the Hermite profile there.
    """

    position: NDArray[np.float64]  # (B, 3)
    frame: NDArray[np.float64]  # (B, 3, 3), rows T, N, B
    points: NDArray[np.float64] | None  # (B, n_sub + 1, 3)
    frames: NDArray[np.float64] | None  # (B, n_sub + 1, 3, 3)
    s_local: NDArray[np.float64]  # (B, n_sub + 1)
    kappa: NDArray[np.float64]  # (B, n_sub + 1)
    tau: NDArray[np.float64]  # (B, n_sub + 1)


def method_id(method: str) -> int:
    """Kernel code of an integrator name; ValueError for an unknown one."""
    try:
        return METHODS.index(method)
    except ValueError:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}") from None


def _batch(x: ArrayLike, shape: tuple[int, ...], name: str) -> NDArray[np.float64]:
    arr = np.ascontiguousarray(x, dtype=np.float64)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    return arr


def rotate_frame_about_tangent(frame: ArrayLike, theta: ArrayLike) -> NDArray[np.float64]:
    """Rotate N and B about T by ``theta`` (right-handed), Eq. (23)'s theta_0.

    ``frame`` is (..., 3, 3) with rows T, N, B; ``theta`` broadcasts against ``frame[..., 0, 0]``.
    N' = cos(theta) N + sin(theta) B, B' = -sin(theta) N + cos(theta) B.
    """
    frame = np.asarray(frame, dtype=np.float64)
    theta = np.asarray(theta, dtype=np.float64)[..., None]
    cos, sin = np.cos(theta), np.sin(theta)
    n, b = frame[..., 1, :], frame[..., 2, :]
    t = np.broadcast_to(frame[..., 0, :], np.broadcast_shapes(frame[..., 0, :].shape, cos.shape))
    return np.stack([t, cos * n + sin * b, cos * b - sin * n], axis=-2)


def advance_segments(
    position: ArrayLike,
    frame: ArrayLike,
    kappa0: ArrayLike,
    kappa1: ArrayLike,
    tau0: ArrayLike,
    tau1: ArrayLike,
    length: ArrayLike,
    n_sub: int,
    method: str = "magnus",
    keep_samples: bool = True,
    parallel: bool | None = None,
) -> SegmentResult:
    """Advance B independent poses over one Hermite segment each (Eq. 12, 17-18).

    Row i integrates kappa from ``kappa0[i]`` to ``kappa1[i]`` and tau from ``tau0[i]`` to
    ``tau1[i]`` (zero end slopes) over arc length ``length[i]`` in ``n_sub`` equal steps of
    ``method`` ("magnus" or "rk4"). Frames must be orthonormal (not checked here).
    Compiled; ``parallel`` None threads over the batch from ``PARALLEL_MIN_WORK`` substeps
    per call, True/False forces it (numba's thread count: ``numba.set_num_threads``).
    """
    pos = np.ascontiguousarray(position, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] != 3:
        raise ValueError(f"position must have shape (B, 3), got {pos.shape}")
    rows = pos.shape[0]
    frm = _batch(frame, (rows, 3, 3), "frame")
    k0, k1, t0, t1, seg_len = (
        _batch(x, (rows,), name)
        for x, name in ((kappa0, "kappa0"), (kappa1, "kappa1"), (tau0, "tau0"), (tau1, "tau1"),
                        (length, "length"))
    )
    if int(n_sub) != n_sub or n_sub < 1:
        raise ValueError(f"n_sub must be a positive integer, got {n_sub!r}")
    n_sub = int(n_sub)
    if not np.all(seg_len >= 0.0):
        raise ValueError("length must be >= 0")
    code = method_id(method)
    out_pos = np.empty((rows, 3))
    out_frm = np.empty((rows, 3, 3))
    if keep_samples:
        pts = np.empty((rows, n_sub + 1, 3))
        frs = np.empty((rows, n_sub + 1, 3, 3))
    else:
        pts, frs = _NO_POINTS, _NO_FRAMES
    s_out, k_out, t_out = (np.empty((rows, n_sub + 1)) for _ in range(3))
    if parallel is None:
        parallel = rows * n_sub >= PARALLEL_MIN_WORK
    kernel = _advance_parallel if parallel else _advance_serial
    kernel(code, pos, frm, k0, k1, t0, t1, seg_len, np.zeros(rows), seg_len, n_sub,
           bool(keep_samples), True, out_pos, out_frm, pts, frs, s_out, k_out, t_out)
    return SegmentResult(
        position=out_pos,
        frame=out_frm,
        points=pts if keep_samples else None,
        frames=frs if keep_samples else None,
        s_local=s_out,
        kappa=k_out,
        tau=t_out,
    )


def advance_partial(
    position: ArrayLike,
    frame: ArrayLike,
    kappa0: ArrayLike,
    kappa1: ArrayLike,
    tau0: ArrayLike,
    tau1: ArrayLike,
    length: ArrayLike,
    s_begin: ArrayLike,
    s_end: ArrayLike,
    n_sub: int = 1,
    method: str = "magnus",
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Like :func:`advance_segments`, but row i goes from local arc length ``s_begin[i]`` to
    ``s_end[i]`` inside its segment (0 <= s_begin <= s_end <= length); returns (position, frame).
    """
    pos = np.ascontiguousarray(position, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] != 3:
        raise ValueError(f"position must have shape (B, 3), got {pos.shape}")
    rows = pos.shape[0]
    frm = _batch(frame, (rows, 3, 3), "frame")
    k0, k1, t0, t1, seg_len, sa, sb = (
        _batch(x, (rows,), name)
        for x, name in ((kappa0, "kappa0"), (kappa1, "kappa1"), (tau0, "tau0"), (tau1, "tau1"),
                        (length, "length"), (s_begin, "s_begin"), (s_end, "s_end"))
    )
    if not np.all((sa >= 0.0) & (sa <= sb) & (sb <= seg_len)):
        raise ValueError("need 0 <= s_begin <= s_end <= length")
    out_pos = np.empty((rows, 3))
    out_frm = np.empty((rows, 3, 3))
    kernel = _advance_parallel if rows * n_sub >= PARALLEL_MIN_WORK else _advance_serial
    kernel(method_id(method), pos, frm, k0, k1, t0, t1, seg_len, sa, sb, int(n_sub), False,
           False, out_pos, out_frm, _NO_POINTS, _NO_FRAMES, _NO_PROFILE, _NO_PROFILE, _NO_PROFILE)
    return out_pos, out_frm


def substeps_per_segment(s_nodes: ArrayLike, spacing: float) -> NDArray[np.int64]:
    """Equal steps per segment so that no step exceeds ``spacing`` (at least one each)."""
    seg = np.diff(np.asarray(s_nodes, dtype=np.float64))
    # a tiny relative slack keeps L = m * spacing from becoming m + 1 steps by rounding
    return np.maximum(1, np.ceil(seg / spacing * (1.0 - 1e-12))).astype(np.int64)


def integrate_profile(
    s_nodes: ArrayLike,
    kappa_nodes: ArrayLike,
    tau_nodes: ArrayLike,
    position: ArrayLike,
    frame: ArrayLike,
    spacing: float,
    method: str = "magnus",
    max_step: float | None = None,
) -> tuple[
    NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
    NDArray[np.float64],
]:
    """Reconstruct a whole path from its nodes (Eq. 12-13, 17-18).

    Returns ``(s (n,), xyz (n, 3), frames (n, 3, 3), kappa (n,), tau (n,))`` sampled at equal
    steps of at most ``spacing`` inside each segment, every node included. The integrator
    steps are the samples, or, with ``max_step`` smaller than ``spacing``, each sample
    interval is split into ``ceil(spacing / max_step)`` equal steps (accuracy independent
    of the output spacing).
    """
    s_nodes = check_nodes(s_nodes)
    k_nodes = _batch(kappa_nodes, s_nodes.shape, "kappa_nodes")
    t_nodes = _batch(tau_nodes, s_nodes.shape, "tau_nodes")
    pos = _batch(position, (3,), "position")
    frm = _batch(frame, (3, 3), "frame")
    if not (math.isfinite(spacing) and spacing > 0.0):
        raise ValueError(f"spacing must be finite and > 0, got {spacing!r}")
    code = method_id(method)
    stride = 1
    if max_step is not None:
        if not (math.isfinite(max_step) and max_step > 0.0):
            raise ValueError(f"max_step must be finite and > 0, got {max_step!r}")
        stride = max(1, math.ceil(spacing / max_step * (1.0 - 1e-12)))
    n_sub = substeps_per_segment(s_nodes, spacing)
    total = int(n_sub.sum()) + 1
    pts = np.empty((1, total, 3))
    frs = np.empty((1, total, 3, 3))
    _integrate_path(code, s_nodes, k_nodes, t_nodes, n_sub, stride, pos, frm, pts, frs)
    seg = np.repeat(np.arange(n_sub.size), n_sub)
    j = np.arange(total - 1) - np.repeat(np.cumsum(n_sub) - n_sub, n_sub)
    # same arithmetic as the kernel's step ends (length * j / m), so node s are exact
    s = np.append(s_nodes[seg] + np.diff(s_nodes)[seg] * j / n_sub[seg], s_nodes[-1])
    frac = np.append(j / n_sub[seg], 1.0)
    seg = np.append(seg, n_sub.size - 1)
    basis = hermite_basis(frac)
    kappa = lerp(k_nodes[seg], k_nodes[seg + 1], basis)
    tau = lerp(t_nodes[seg], t_nodes[seg + 1], basis)
    return s, pts[0], frs[0], kappa, tau
