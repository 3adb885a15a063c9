"""Shortened pipes whose die would chatter: the die-tilt rows of ``fpro.refine.shorten``."""

from __future__ import annotations

import numpy as np

from fpro.geometry.path import PipePath
from fpro.manufacturing.feasible import NodeLimits
from fpro.manufacturing.params import BendLimits, MachineParams
from fpro.manufacturing.program import build_program, path_chatter
from fpro.refine import ClosureConfig, close_route, shorten_route
from fpro.refine.closure import _Judge, _smooth_die
from fpro.refine.shorten import DieTilt

MACHINE = MachineParams()  # the paper's helix radius form, k A0 / R_min = 0.6
R = 100.0


def _tilt(helix: bool = True) -> DieTilt:
    limits = NodeLimits.from_limits(BendLimits(), MACHINE)
    return DieTilt(0.6, limits.radius_mm, 60.0, helix, 60.0, 400.0)


def _on_circle(kr: float) -> float:
    """tau R of the point with kappa R = kr on the Eq. 19 boundary (upper half)."""
    return float(np.sqrt(kr - kr * kr))


def test_die_tilt_is_eq8_on_the_eq19_boundary():
    die = DieTilt.of_machine(MACHINE, NodeLimits.from_limits(BendLimits(), MACHINE), 400.0)
    kr = np.array([0.926, 0.381, 0.2])
    tr = np.array([_on_circle(k) for k in kr])
    np.testing.assert_allclose(np.degrees(die.tilt(kr, tr)), 36.87, atol=0.05)
    assert die.window_mm == 60.0 and die.die_mm == 60.0


def test_die_tilt_rows_flag_a_dip_between_two_far_apart_boundary_nodes():
    # port, two boundary nodes 16 mm apart, end of curvature: alpha 0 -> 36.9, down
    # about 6 deg on the chord between them, up again, then 0: three turning points
    s = np.array([[0.0, 6.0, 22.0, 100.0]])
    kr = np.array([[0.0, 0.926, 0.381, 0.0]])
    tr = np.array([[0.0, _on_circle(0.926), _on_circle(0.381), 0.0]])
    assert _tilt().rows(s, kr, tr).min() < -3.0
    # the bending radius form: alpha follows kappa, monotone on each chord
    assert _tilt(helix=False).rows(s, kr, tr).min() >= 0.0


def test_die_tilt_rows_pass_a_constant_helix():
    s = np.array([[0.0, 10.0, 150.0, 290.0, 300.0]])
    kr = np.array([[0.0, 0.2, 0.2, 0.2, 0.0]])
    tr = np.array([[0.0, 0.4, 0.4, 0.4, 0.0]])
    assert _tilt().rows(s, kr, tr).min() >= 0.0


def test_die_tilt_of_a_reversed_bend_has_the_sign_of_kappa():
    # bend reversal: the die crosses its centre and tilts the other way (as the mapping)
    kr = np.array([0.5, -0.5])
    np.testing.assert_allclose(np.degrees(_tilt().tilt(kr, np.zeros(2))), [17.46, -17.46],
                               atol=0.01)  # fmt: skip


def test_path_chatter_is_the_programs_verdict():
    path = _chattering_pipe()
    assert not path_chatter(path, MACHINE).ok
    program = build_program(path, MACHINE, BendLimits())
    assert not program.chatter_free
    assert len(path_chatter(path, MACHINE).events) == len(program.chatter.events)


def _closed_chattering_pipe(kit):
    """:func:`_chattering_pipe` closed on its own end (open space): (closure, target
    position, target direction out of the port)."""
    path = _chattering_pipe()
    end = path.sample(1.0)
    target, direction = end.xyz[-1], -end.tangent[-1]
    closed = close_route(path, target, direction, kit.OpenSpace(), BendLimits(),
                         clearance_radius=kit.RADIUS, machine=MACHINE)
    return closed, target, direction


def test_a_closed_pipe_whose_die_chatters_is_smoothed(kit):
    # nodes on the Eq. 19 boundary at far-apart points of it, as shortening leaves them
    closed, target, direction = _closed_chattering_pipe(kit)
    assert closed.closed and not path_chatter(closed.path, MACHINE).ok
    judge = _Judge(target, -direction, kit.OpenSpace(), kit.RADIUS, BendLimits(),
                   NodeLimits.from_limits(BendLimits(), MACHINE), MACHINE, ClosureConfig())
    smooth = _smooth_die(closed, judge)
    assert smooth.closed
    assert path_chatter(smooth.path, MACHINE).ok, path_chatter(smooth.path, MACHINE).events
    m = kit.measure(smooth.path, target, -direction, kit.OpenSpace(), kit.RADIUS)
    assert m.position_error_mm <= 0.5 and m.angle_error_deg <= 0.5 and m.mvr_percent == 0.0
    assert build_program(smooth.path, MACHINE, BendLimits()).manufacturable
    # a pipe that does not chatter is returned as it is
    assert _smooth_die(smooth, judge) is smooth


def test_shortening_leaves_no_chatter(kit):
    closed, target, direction = _closed_chattering_pipe(kit)
    short = shorten_route(closed, target, direction, kit.OpenSpace(), BendLimits(),
                          clearance_radius=kit.RADIUS, machine=MACHINE)
    assert short.closed and path_chatter(short.path, MACHINE).ok


def _chattering_pipe() -> PipePath:
    """A 700 mm pipe whose nodes jump between two far-apart points of the Eq. 19 circle
    every 15 mm, then run straight to the end."""
    from tests.refine.conftest import START

    def on_circle(kr: float, sign: float) -> tuple[float, float]:
        return kr / R, sign * np.sqrt(kr - kr * kr) / R

    nodes = [(0.0, 0.0, 0.0)]
    s = 6.0
    for i in range(8):
        k, t = on_circle(0.93 if i % 2 == 0 else 0.38, 1.0)
        nodes.append((s, k, t))
        s += 15.0
    nodes += [(s + 20.0, 0.0, 0.0), (s + 400.0, 0.0, 0.0)]
    s_, k_, t_ = (np.array(v) for v in zip(*nodes, strict=True))
    return PipePath(s_, k_, t_, START, 25.0, "chatter", 0.0)


def test_route_delivers_a_closed_pipe_whose_die_does_not_chatter_before_a_shorter_one():
    from types import SimpleNamespace

    from fpro.route import _preference
    from fpro.search import ClosedSeed

    chattering = _chattering_pipe()
    smooth = PipePath(np.array([0.0, 6.0, 300.0, 306.0, 1000.0]),
                      np.array([0.0, 0.002, 0.002, 0.0, 0.0]),
                      np.array([0.0, 0.001, 0.001, 0.0, 0.0]),
                      chattering.start, 25.0, "smooth", 0.0)  # fmt: skip
    assert smooth.length > chattering.length and path_chatter(smooth, MACHINE).ok

    def seed(path: PipePath, closed: bool = True) -> ClosedSeed:
        closure = SimpleNamespace(closed=closed, path=path, end_position_error_mm=9.0,
                                  end_angle_error_deg=9.0, min_clearance_mm=1.0)  # fmt: skip
        return ClosedSeed(closure, {"seed": path.name})

    seeds = [seed(chattering), seed(smooth), seed(chattering, closed=False)]
    best = min(seeds, key=lambda r: _preference(r, MACHINE))
    assert best.seed["seed"] == "smooth"
    # closed comes first: a chattering closed pipe beats one that does not close
    best = min(seeds[::2], key=lambda r: _preference(r, MACHINE))
    assert best.closure.closed
