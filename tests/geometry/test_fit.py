"""The centre-line fitter: exact pipes sampled as polylines come back within 0.5 mm."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from fpro.errors import InputError
from fpro.geometry.fit import fit_centreline
from fpro.geometry.path import PipePath, StartPose
from fpro.manufacturing.feasible import eq11_ok

R_MIN = 100.0
KAPPA = (0.0, 0.01)
TAU = (-0.005, 0.005)


def _random_pipe(rng: np.random.Generator) -> PipePath:
    """A feasible pipe: straight ends, inner nodes inside the Eq. 11 disk, 8-16 segments."""
    n = int(rng.integers(8, 17))
    spacing = float(rng.uniform(15.0, 30.0))
    kappa = np.zeros(n + 1)
    tau = np.zeros(n + 1)
    kappa[1:-1] = rng.uniform(0.0, KAPPA[1], n - 1)
    reach = np.sqrt(np.maximum(kappa / R_MIN - kappa**2, 0.0))
    tau[1:-1] = rng.uniform(-1.0, 1.0, n - 1) * reach[1:-1]
    tangent = rng.normal(size=3)
    tangent /= np.linalg.norm(tangent)
    normal = np.cross(tangent, rng.normal(size=3))
    start = StartPose(rng.uniform(-100, 100, 3), tangent, normal / np.linalg.norm(normal))
    return PipePath(spacing * np.arange(n + 1), kappa, tau, start, 12.0,
                    theta=float(rng.uniform(-np.pi, np.pi)))  # fmt: skip


@pytest.mark.parametrize("seed", range(30))
def test_exact_pipes_come_back_within_half_a_millimetre(seed):
    rng = np.random.default_rng(seed)
    pipe = _random_pipe(rng)
    polyline = pipe.sample(1.0)
    spacing = float(np.diff(pipe.nodes_s)[0])
    fit = fit_centreline(polyline.xyz, r_min_mm=R_MIN, kappa_range=KAPPA, tau_range=TAU,
                         diameter=12.0, start_direction=pipe.start.tangent,
                         end_direction=polyline.tangent[-1],
                         node_spacing_mm=spacing)  # fmt: skip
    # within 0.5 mm of the original everywhere, both ways
    samples = fit.path.sample(0.5)
    original = pipe.sample(0.5)
    assert fit.max_error_mm < 0.5
    back, _ = cKDTree(samples.xyz).query(original.xyz)
    assert back.max() < 0.5
    np.testing.assert_allclose(samples.xyz[-1], original.xyz[-1], atol=0.5)
    assert eq11_ok(samples.kappa, samples.tau, R_MIN).all()  # Eq. 19 everywhere
    assert fit.path.nodes_kappa[0] == fit.path.nodes_tau[0] == 0.0
    assert fit.path.nodes_kappa[-1] == fit.path.nodes_tau[-1] == 0.0


def test_a_polyline_with_a_corner_is_fitted_inside_the_limits_and_reports_its_error():
    corner = np.array([[0.0, 0, 0], [200.0, 0, 0], [200.0, 200.0, 0]])
    fit = fit_centreline(corner, r_min_mm=R_MIN, kappa_range=KAPPA, tau_range=TAU,
                         diameter=12.0)  # fmt: skip
    samples = fit.path.sample(0.5)
    assert eq11_ok(samples.kappa, samples.tau, R_MIN).all()
    # a sharp corner cannot be bent at R_min >= 100 mm: the error says how far off it is
    assert 5.0 < fit.max_error_mm < 100.0
    assert fit.rms_error_mm <= fit.max_error_mm


@pytest.mark.parametrize("points", [[[0, 0, 0]], [[0, 0, 0], [0, 0, 0]], [[0, 0, np.nan]] * 3])
def test_bad_polylines_are_refused(points):
    with pytest.raises(InputError):
        fit_centreline(np.array(points, float), r_min_mm=R_MIN, kappa_range=KAPPA,
                       tau_range=TAU, diameter=12.0)  # fmt: skip
