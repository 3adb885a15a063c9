"""Node bounds (Eq. 11, 19, 20), settings and bad input of the closure."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from fpro.errors import InputError
from fpro.geometry.hermite import hermite_eval
from fpro.geometry.path import PipePath
from fpro.manufacturing.feasible import eq11_ok, eq19_ok
from fpro.manufacturing.params import BendLimits, MachineParams
from fpro.refine import ClosureConfig, NodeLimits, close_route, load_closure_config

LIMITS = BendLimits()
NODE_LIMITS = NodeLimits.from_limits(LIMITS)
unit = st.floats(0.0, 1.0)
signed = st.floats(-1.0, 1.0)


def _node(a: float, b: float) -> tuple[float, float]:
    """A point of the Eq. 19 disk from two numbers in [0, 1] x [-1, 1]."""
    kappa = a * NODE_LIMITS.kappa_max
    return kappa, b * float(NODE_LIMITS.tau_cap(kappa))


@settings(max_examples=200, deadline=None)
@given(unit, signed, unit, signed)
def test_hermite_between_feasible_nodes_stays_feasible(a0, b0, a1, b1) -> None:
    """Both profiles share the basis h(u) in [0, 1]: samples are convex combinations of the
    nodes, and the Eq. 19 disk is convex, so Eq. 11 holds at every sample."""
    (k0, t0), (k1, t1) = _node(a0, b0), _node(a1, b1)
    s_nodes = np.array([0.0, 37.0])
    s = np.linspace(0.0, 37.0, 301)
    kappa = hermite_eval(s_nodes, np.array([k0, k1]), s)
    tau = hermite_eval(s_nodes, np.array([t0, t1]), s)
    assert np.all(eq11_ok(kappa, tau, LIMITS.R_min_mm))


def test_box_feasible_node_can_break_eq11_and_projection_repairs_it() -> None:
    """Eq. 20 is a relaxation: (kappa = 0.01, tau = 0.002) is in the box, not in Eq. 19,
    and the Hermite samples from (0, 0) towards it break Eq. 11; projected, none does."""
    assert not eq19_ok(0.01, 0.002, LIMITS.R_min_mm)
    s_nodes, s = np.array([0.0, 20.0]), np.linspace(0.0, 20.0, 41)
    kappa = hermite_eval(s_nodes, np.array([0.0, 0.01]), s)
    tau = hermite_eval(s_nodes, np.array([0.0, 0.002]), s)
    assert not np.all(eq11_ok(kappa, tau, LIMITS.R_min_mm))
    k1, t1 = NODE_LIMITS.project(np.array([0.01]), np.array([0.002]))
    assert NODE_LIMITS.node_ok(k1, t1).all()
    kappa = hermite_eval(s_nodes, np.array([0.0, k1[0]]), s)
    tau = hermite_eval(s_nodes, np.array([0.0, t1[0]]), s)
    assert np.all(eq11_ok(kappa, tau, LIMITS.R_min_mm))


@settings(max_examples=200, deadline=None)
@given(st.floats(-0.005, 0.02), st.floats(-0.01, 0.01))
@example(0.01, 1e-9)  # on the disk at kappa = 1/R_min, outside by less than the rounding slack
def test_projection_lands_in_the_node_set(kappa, tau) -> None:
    k, t = NODE_LIMITS.project(np.array([kappa]), np.array([tau]))
    assert NODE_LIMITS.node_ok(k, t).all()
    # Eq. 19 in its division-free Eq. 11 form (the root form cancels badly for tiny kappa)
    assert eq11_ok(k, t, LIMITS.R_min_mm).all()
    # nodes inside without slack are left alone; one outside by less than the check's
    # rounding slack is moved just inside, as any node outside is
    if NODE_LIMITS.node_ok(np.array([kappa]), np.array([tau]), rtol=0.0).all():
        assert (k[0], t[0]) == (kappa, tau)


def test_die_bound_raises_the_radius() -> None:
    machine = MachineParams(k=1.5, A0_mm=100.0)  # k A0 = 150 mm > R_min = 100 mm
    helix = NodeLimits.from_limits(LIMITS, machine)
    assert helix.radius_mm == 150.0 and helix.kappa_max == pytest.approx(1 / 150)
    bending = NodeLimits.from_limits(LIMITS, machine.model_copy(update={"radius_form": "bending"}))
    assert bending.radius_mm == 100.0 and bending.kappa_max == pytest.approx(1 / 150)


def test_ranges_without_zero_are_rejected() -> None:
    with pytest.raises(InputError, match="kappa_range"):
        NodeLimits.from_limits(BendLimits(kappa_range=(0.001, 0.01)))
    with pytest.raises(InputError, match="tau_range"):
        NodeLimits.from_limits(BendLimits(tau_range=(0.001, 0.004)))


def _route(kit) -> PipePath:
    return kit.route_from(kit.known_pipe(), np.array([0.001]), np.array([0.0]))


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"target_position": [0.0, np.nan, 1.0]}, "target_position"),
    ({"target_position": [0.0, 1.0]}, "target_position"),
    ({"target_direction_out": [0.0, 0.0, 0.0]}, "target_direction_out"),
    ({"clearance_radius": -1.0}, "clearance_radius"),
    ({"clearance_radius": float("inf")}, "clearance_radius"),
])
def test_bad_arguments(kit, kwargs, field) -> None:
    args = {"target_position": [0.0, 0.0, 300.0], "target_direction_out": [0.0, 0.0, -1.0],
            "clearance_radius": 15.0} | kwargs
    with pytest.raises(InputError, match=field):
        close_route(_route(kit), args["target_position"], args["target_direction_out"],
                    kit.OpenSpace(), LIMITS, clearance_radius=args["clearance_radius"],
                    machine=None)


def test_route_must_start_straight(kit) -> None:
    route = PipePath([0.0, 20.0, 40.0], [0.001, 0.002, 0.0], [0.0, 0.0, 0.0], kit.START, 25.0)
    with pytest.raises(InputError, match=r"nodes\[0\]"):
        close_route(route, [0, 0, 100.0], [0, 0, -1.0], kit.OpenSpace(), LIMITS,
                    clearance_radius=15.0, machine=None)


def test_config_file(tmp_path) -> None:
    good = tmp_path / "closure.yaml"
    good.write_text("position_tol_mm: 0.1\nfree_node_stages: [2, 4]\n")
    cfg = load_closure_config(good)
    assert cfg.position_tol_mm == 0.1 and cfg.free_node_stages == (2, 4)
    assert cfg.angle_tol_deg == ClosureConfig().angle_tol_deg
    bad = tmp_path / "bad.yaml"
    bad.write_text("angle_tol_deg: -1\n")
    with pytest.raises(InputError, match=r"bad.yaml: angle_tol_deg = -1"):
        load_closure_config(bad)
    bad.write_text("ds_min_mm: 80\n")
    with pytest.raises(InputError, match="ds_min_mm"):
        load_closure_config(bad)
    bad.write_text("tolerance: 1\n")
    with pytest.raises(InputError, match="tolerance"):
        load_closure_config(bad)
    with pytest.raises(InputError, match="file not found"):
        load_closure_config(tmp_path / "missing.yaml")
