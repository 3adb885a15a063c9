"""Closure in the built-in ``simple`` scene, on its cached signed-distance field."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fpro.geometry.path import PipePath, StartPose
from fpro.manufacturing.constraints import mvr_percent
from fpro.manufacturing.feasible import eq11_ok
from fpro.refine import NodeLimits, close_task
from fpro.scene import Port, load_field, load_scene
from fpro.scene.model import ManufacturingSpec

#: A pipe from port A of task S-1 over the block (0.44 mm clearance there) that ends near
#: the top of the scene bounds: nodes (s, kappa, tau), found by a seeded random search and
#: re-verified below. Its end pose defines the target port of the test task.
NODES = np.array([
    [0.0, 0.0, 0.0], [13.8946, 2.85886e-04, 1.66647e-03], [26.3798, 5.63561e-03, 4.19634e-03],
    [41.0182, 9.01769e-03, 2.97626e-03], [58.2855, 4.52613e-03, -7.10144e-04],
    [72.5783, 3.66086e-03, 4.81733e-03], [88.0977, 8.31513e-03, 3.74298e-03],
    [107.050, 2.13182e-03, -1.18771e-03], [123.454, 1.12762e-04, -1.05589e-03],
    [140.113, 6.38740e-03, 3.18897e-03], [153.563, 4.49313e-03, 1.40509e-03],
    [167.528, 2.92917e-03, -3.18505e-03], [182.227, 3.48524e-03, 4.16847e-03],
    [196.433, 3.37277e-03, -2.62048e-03], [213.640, 5.31609e-03, -1.93947e-03],
    [228.036, 5.23188e-03, 3.65724e-03], [243.311, 0.0, 0.0], [272.961, 0.0, 0.0],
])
START_NORMAL = np.array([0.0, 0.322935, 0.946421])


@pytest.fixture(scope="module")
def setting():
    scene = load_scene("simple")
    field = load_field(scene)
    task = scene.tasks["S-1"]
    start = StartPose(task.start.position, task.start.direction,
                      START_NORMAL / np.linalg.norm(START_NORMAL))
    pipe = PipePath(NODES[:, 0], NODES[:, 1], NODES[:, 2], start, task.diameter, "S-1")
    smp = pipe.sample(0.5)
    target = Port("T", smp.xyz[-1].copy(), -smp.tangent[-1], task.diameter)
    return scene, field, dataclasses.replace(task, target=target), pipe


def test_fixture_is_an_exact_pipe(setting) -> None:
    _, field, task, pipe = setting
    smp = pipe.sample(0.5)
    assert float(field.distance(smp.xyz).min()) - task.radius > 0.3
    assert np.all(eq11_ok(smp.kappa, smp.tau, 100.0))


def test_closure_in_the_simple_scene(setting, kit) -> None:
    scene, field, task, pipe = setting
    route = kit.route_from(pipe, np.array([0.0015, -0.002, 0.0025]),
                           np.array([0.001, -0.001, 0.0015]))
    target, tangent = task.target.position, -task.target.direction
    result = close_task(route, task, field, scene.manufacturing.limits,
                        machine=scene.manufacturing.machine)
    m = kit.measure(result.path, target, tangent, field, task.radius)
    assert result.closed, result.message
    assert m.position_error_mm <= 0.5 and m.angle_error_deg <= 0.5
    assert m.min_clearance_mm >= 0.0 and m.mvr_percent == 0.0
    assert m.zero_ends and m.lead_out_straight and m.nodes_in_ranges and m.nodes_eq19
    assert np.array_equal(result.path.start.normal, route.start.normal)
    metrics = result.metrics()
    assert metrics["collision_free"] and metrics["closed"]
    assert metrics["pl_mm"] == result.path.nodes.s[-1]


def test_close_task_requires_the_machine(setting, kit) -> None:
    """No silent default: a caller that forgets the machine would drop the die bound."""
    scene, field, task, pipe = setting
    with pytest.raises(TypeError, match="machine"):
        close_task(pipe, task, field, scene.manufacturing.limits)


def test_scene_closure_honours_the_die_bound(setting, kit) -> None:
    """A scene whose die has k·A0 = 120 mm > R_min = 100 mm: the node radius rises to
    120 mm (helix form) and the scene's machine passed to close_task enforces it."""
    scene, field, task, pipe = setting
    spec = ManufacturingSpec.model_validate({**scene.manufacturing.model_dump(),
                                             "A0_mm": 80.0})  # fmt: skip
    machine, limits = spec.machine, spec.limits
    assert machine.k * machine.A0_mm == pytest.approx(120.0) and limits.R_min_mm == 100.0
    assert NodeLimits.from_limits(limits, machine).radius_mm == pytest.approx(120.0)
    route = kit.route_from(pipe, np.array([0.0015, -0.002, 0.0025]),
                           np.array([0.001, -0.001, 0.0015]))
    assert np.any(route.nodes.kappa > 1 / 120)  # the route breaks the die bound
    result = close_task(route, task, field, limits, machine=machine)
    assert result.closed, result.message
    smp = result.path.sample(0.5)
    assert float(mvr_percent(smp.kappa, smp.tau, limits, machine)) == 0.0
    assert np.all(eq11_ok(result.path.nodes.kappa, result.path.nodes.tau, 120.0 * (1 - 1e-9)))
    bent = smp.kappa > 0
    r0 = smp.kappa[bent] / (smp.kappa[bent] ** 2 + smp.tau[bent] ** 2)
    assert r0.min() >= 120.0 * (1 - 1e-9)
