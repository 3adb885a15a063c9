"""The search reference: lattice A*, shortcutting, fillets; routes on ``simple``."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from fpro.env.task import RoutingTask
from fpro.methods.registry import MethodResult
from fpro.methods.search import ROUTE_FILE, run_search
from fpro.scene import CollisionField, load_field, load_scene
from fpro.search import SearchConfig, fillet_polyline, route_search, segments_free, shortcut
from fpro.search.lattice import lattice_route

#: A hand-made route for S-1 over the block (ports, up to z = 240, across, down).
FEASIBLE_S1 = np.array([[65, 150, 150], [100, 150, 150], [100, 150, 240], [400, 150, 240],
                        [400, 150, 150], [435, 150, 150]], float)  # fmt: skip


@pytest.fixture(scope="module")
def simple():
    scene = load_scene("simple")
    return scene, load_field(scene)


@pytest.fixture(scope="module")
def s1_route(simple):
    scene, field = simple
    return route_search(scene, "S-1", field=field)


def test_route_is_collision_free_and_meets_the_ports(simple, s1_route):
    scene, field = simple
    task = RoutingTask.from_scene(scene, "S-1")
    line = s1_route.centreline
    assert s1_route.metrics["cfi"]
    assert not np.asarray(field.collides(line.xyz, task.collision_radius)).any()
    # against the exact obstacle geometry, within the field's interpolation error
    assert scene.exact_distance(line.xyz).min() > task.collision_radius - 0.5
    np.testing.assert_allclose(line.xyz[[0, -1]], [task.start_position, task.target_position],
                               atol=1e-9)  # fmt: skip
    np.testing.assert_allclose(line.tangent[0], task.start_frame[0], atol=1e-12)
    np.testing.assert_allclose(line.tangent[-1], task.target_tangent, atol=1e-12)
    # G1: consecutive tangents turn by at most kappa * ds (no kinks)
    t = line.tangent
    turn = np.arccos(np.clip(np.sum(t[1:] * t[:-1], axis=1), -1.0, 1.0))
    assert np.all(turn <= np.diff(line.s) * np.maximum(line.kappa[1:], line.kappa[:-1]) + 1e-7)


def test_route_is_shorter_than_a_known_feasible_route(simple, s1_route):
    scene, field = simple
    task = RoutingTask.from_scene(scene, "S-1")
    assert segments_free(FEASIBLE_S1[:-1], FEASIBLE_S1[1:], field, task.collision_radius,
                         1.0).all()  # fmt: skip
    feasible = np.linalg.norm(np.diff(FEASIBLE_S1, axis=0), axis=1).sum()
    straight = np.linalg.norm(task.target_position - task.start_position)
    assert straight < s1_route.metrics["pl_mm"] < feasible - 100.0
    # on S-1 every corner takes an R_min fillet: curvature 1/R_min at most, MVR 0
    m = s1_route.metrics
    assert m["corners"] == m["corners_at_r_min"] > 0 and m["mvr_percent"] == 0.0
    assert s1_route.centreline.kappa.max() == pytest.approx(1.0 / task.limits.R_min_mm)


def test_lattice_edges_are_collision_free_without_sampling(simple):
    """The edge rule (d(u) + d(v) - l) / 2 >= r is sound: every A* edge, sampled at 0.5 mm,
    is clear of the obstacles at the tube radius."""
    scene, field = simple
    task = RoutingTask.from_scene(scene, "S-1")
    a = task.start_position + 30.0 * task.start_frame[0]
    b = task.target_position - 30.0 * task.target_tangent
    points, expanded = lattice_route(task, field, a, b, 10.0, 1.0)
    assert expanded > 0 and len(points) > 10
    assert segments_free(points[:-1], points[1:], field, task.collision_radius, 0.5).all()


def _empty_field() -> CollisionField:
    return CollisionField(np.full((41, 41, 41), 1000.0, np.float32), np.zeros(3), np.full(3, 5.0))


class _Task:
    """The parts of a RoutingTask that lattice_route reads."""

    name = "free"
    bounds_lo, bounds_hi = np.zeros(3), np.full(3, 200.0)
    collision_radius = 12.5


def test_astar_is_optimal_on_an_empty_lattice():
    """Without obstacles the lattice route's cost is the 26-connected (octile) distance
    between its end nodes, and shortcutting collapses it to one segment."""
    field = _empty_field()
    a, b = np.array([20.0, 30.0, 40.0]), np.array([170.0, 90.0, 60.0])
    points, _ = lattice_route(_Task(), field, a, b, 10.0, 1.0)
    np.testing.assert_allclose(points[[0, -1]], [a, b])
    inner = points[1:-1]
    d = np.sort(np.abs(inner[-1] - inner[0]) / 10.0)[::-1]
    octile = 10.0 * (math.sqrt(3) * d[2] + math.sqrt(2) * (d[1] - d[2]) + (d[0] - d[1]))
    cost = np.linalg.norm(np.diff(inner, axis=0), axis=1).sum()
    assert cost == pytest.approx(octile, rel=1e-12)
    np.testing.assert_allclose(shortcut(points, field, 12.5, 1.0), [a, b])


def test_fillet_of_a_right_angle_is_a_quarter_circle():
    field = _empty_field()
    r = 60.0
    poly = np.array([[0.0, 0.0, 100.0], [150.0, 0.0, 100.0], [150.0, 150.0, 100.0]])
    line = fillet_polyline(poly, field, 12.5, r, SearchConfig())
    assert line.radii.tolist() == [r]
    assert line.s[-1] == pytest.approx(300.0 - 2 * r + 0.5 * math.pi * r, rel=1e-12)
    arc = line.kappa > 0
    np.testing.assert_allclose(line.kappa[arc], 1.0 / r)
    centre = np.array([150.0 - r, r, 100.0])
    np.testing.assert_allclose(np.linalg.norm(line.xyz[arc] - centre, axis=1), r, rtol=1e-12)
    assert arc.sum() == pytest.approx(0.5 * math.pi * r, abs=1.5)
    # legs too short for the radius: the fillet shrinks to the leg budget
    short = fillet_polyline(poly * [0.2, 0.2, 1.0], field, 12.5, r, SearchConfig())
    assert short.radii[0] == pytest.approx(30.0)


def test_run_search_is_a_method_fn(simple, tmp_path):
    scene, _ = simple
    result = run_search(scene, "S-2", 0, 0, tmp_path)
    assert isinstance(result, MethodResult) and result.method == "search"
    assert result.steps == 0 and result.path is None and result.progress_csv is None
    np.testing.assert_allclose(np.diff(result.s[:-1]), 1.0)
    assert result.xyz.shape == (len(result.s), 3) and len(result.tau) == len(result.s)
    assert np.all(result.tau == 0.0)  # lines and planar arcs
    m = result.metrics
    assert m["cfi"] and m["success"] and m["pl_mm"] == pytest.approx(result.s[-1])
    # MVR as every row: the percentage of 1 mm samples breaking Eq. 11 (here kappa > 1/R_min)
    r_min = scene.manufacturing.limits.R_min_mm
    assert m["mvr_percent"] == pytest.approx(100.0 * np.mean(result.kappa > 1.0 / r_min))
    saved = json.loads((tmp_path / ROUTE_FILE).read_text())
    assert saved["metrics"]["pl_mm"] == pytest.approx(m["pl_mm"])
