"""Hermite profiles (Eq. 17-18, zero node slopes) against scipy and their C1 continuity."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicHermiteSpline

from fpro.geometry.hermite import hermite_derivative, hermite_eval


@st.composite
def node_sets(draw):
    n = draw(st.integers(2, 9))
    steps = draw(st.lists(st.floats(0.5, 40.0), min_size=n - 1, max_size=n - 1))
    s = np.concatenate([[0.0], np.cumsum(steps)])
    values = np.array(draw(st.lists(st.floats(-0.02, 0.02), min_size=n, max_size=n)))
    return s, values


@given(node_sets())
@settings(max_examples=60, deadline=None)
def test_matches_scipy_cubic_hermite_with_zero_slopes(nodes):
    s, v = nodes
    ref = CubicHermiteSpline(s, v, np.zeros_like(v))
    q = np.linspace(s[0], s[-1], 397)
    np.testing.assert_allclose(hermite_eval(s, v, q), ref(q), rtol=0, atol=1e-15)
    np.testing.assert_allclose(hermite_derivative(s, v, q), ref.derivative()(q), rtol=0,
                               atol=1e-15)


@given(node_sets())
@settings(max_examples=60, deadline=None)
def test_value_and_derivative_continuous_at_nodes(nodes):
    s, v = nodes
    delta = 1e-7
    inner = s[1:-1]
    left, right = hermite_eval(s, v, inner - delta), hermite_eval(s, v, inner + delta)
    # |H''| <= 6 |jump| / L^2 and H' = 0 at a node: H' is O(delta), the value O(delta^2)
    curvature_bound = 6.0 * np.max(np.abs(np.diff(v))) / np.min(np.diff(s)) ** 2
    assert np.all(np.abs(right - left) <= curvature_bound * delta**2 * 1.01 + 1e-17)
    np.testing.assert_array_equal(hermite_eval(s, v, s), v)
    for side in (inner - delta, inner + delta):
        assert np.all(np.abs(hermite_derivative(s, v, side)) <= curvature_bound * delta * 1.01)
    np.testing.assert_array_equal(hermite_derivative(s, v, s), 0.0)


def test_profile_between_nodes_is_monotone_smoothstep():
    s, v = np.array([0.0, 10.0]), np.array([0.0, 1.0])
    q = np.array([0.0, 2.5, 5.0, 7.5, 10.0])
    np.testing.assert_allclose(hermite_eval(s, v, q), [0, 0.15625, 0.5, 0.84375, 1.0])
    assert np.all(np.diff(hermite_eval(s, v, np.linspace(0, 10, 101))) > 0)


def test_beyond_the_ends_continues_with_end_values():
    s, v = np.array([0.0, 5.0, 9.0]), np.array([0.3, -0.1, 0.2])
    np.testing.assert_array_equal(hermite_eval(s, v, [-1.0, 12.0]), [0.3, 0.2])
    np.testing.assert_array_equal(hermite_derivative(s, v, [-1.0, 12.0]), [0.0, 0.0])


def test_vector_values_and_query_shapes():
    s = np.array([0.0, 4.0, 10.0])
    v = np.array([[0.0, 1.0], [2.0, -1.0], [0.5, 0.0]])
    q = np.array([[1.0, 5.0, 9.0], [0.0, 4.0, 10.0]])
    out = hermite_eval(s, v, q)
    assert out.shape == (2, 3, 2)
    for col in range(2):
        np.testing.assert_array_equal(out[..., col], hermite_eval(s, v[:, col], q))


@pytest.mark.parametrize("bad", [[0.0], [0.0, 0.0, 1.0], [0.0, 2.0, 1.0], [0.0, np.nan]])
def test_rejects_bad_node_positions(bad):
    with pytest.raises(ValueError):
        hermite_eval(bad, np.zeros(len(bad)), 0.5)
