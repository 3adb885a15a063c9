"""The built-in aeroengine: realistic layout and eight non-trivial, feasible pipe tasks.

Feasibility is shown by a stored route per task (``aeroengine_routes.json``, made by
``find_routes.py`` in this folder) that this test re-integrates with Eq. (12) and checks
from scratch: end position and tangent, kappa/tau ranges (Eq. 20) with zero ends, and no
collision at diameter/2 + clearance. A stored route that is re-verified is a proof that a
route exists; it keeps the test fast.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fpro.geometry.frenet import integrate_profile
from fpro.scene import PipeTask, load_field, load_scene
from fpro.scene.model import MeshObstacle, RevolveObstacle, TorusObstacle

ROUTES = Path(__file__).with_name("aeroengine_routes.json")
TASKS = [f"Pipe-{i}" for i in range(1, 9)]
END_MM = 1.0
END_DEG = 1.0
FREE_RUN_MM = 60.0  # each port direction is free of obstacles this far


@pytest.fixture(scope="module")
def engine():
    return load_scene("aeroengine")


@pytest.fixture(scope="module")
def engine_field(engine, tmp_path_factory):
    return load_field(engine, cache_dir=tmp_path_factory.mktemp("engine-cache"))


def integrate_route(task: PipeTask, route: dict) -> tuple[np.ndarray, ...]:
    """(s, xyz, frames, kappa, tau) of a stored route, starting at the start port."""
    return integrate_profile(
        np.asarray(route["s"]),
        np.asarray(route["kappa"]),
        np.asarray(route["tau"]),
        task.start.position,
        np.asarray(route["frame"]),
        2.0,
        method="magnus",
    )


def route_problems(scene, field, task: PipeTask, route: dict) -> list[str]:
    """Every way in which ``route`` fails to be a feasible pipe for ``task`` (empty: ok)."""
    lim = scene.manufacturing.limits
    problems = []
    frame = np.asarray(route["frame"])
    if not np.allclose(frame @ frame.T, np.eye(3), atol=1e-9) or np.linalg.det(frame) < 0:
        problems.append("start frame is not a right-handed orthonormal frame")
    if not np.allclose(frame[0], task.start.direction, atol=1e-9):
        problems.append("start tangent is not the start port direction")
    k, t = np.asarray(route["kappa"]), np.asarray(route["tau"])
    if not (k[0] == k[-1] == t[0] == t[-1] == 0.0):
        problems.append("kappa and tau are not zero at both ends")
    _, xyz, frames, kappa, tau = integrate_route(task, route)
    if kappa.min() < lim.kappa_range[0] or kappa.max() > lim.kappa_range[1]:
        problems.append(f"kappa leaves {lim.kappa_range}: [{kappa.min()}, {kappa.max()}]")
    if tau.min() < lim.tau_range[0] or tau.max() > lim.tau_range[1]:
        problems.append(f"tau leaves {lim.tau_range}: [{tau.min()}, {tau.max()}]")
    end_err = float(np.linalg.norm(xyz[-1] - task.target.position))
    if end_err > END_MM:
        problems.append(f"end misses the target port by {end_err:.2f} mm")
    cos = float(np.clip(frames[-1, 0] @ -task.target.direction, -1, 1))
    if np.degrees(np.arccos(cos)) > END_DEG:
        problems.append(f"end tangent is {np.degrees(np.arccos(cos)):.2f} deg off the port")
    hits = field.collides(xyz, task.radius)
    if hits.any():
        problems.append(f"{int(hits.sum())} samples collide in the field")
    exact = scene.exact_distance(xyz)
    if (exact < task.radius).any():
        problems.append(f"exact clearance {exact.min() - task.radius:.2f} mm < 0")
    return problems


def test_engine_looks_like_an_engine(engine):
    casing = [ob for ob in engine.obstacles if isinstance(ob, RevolveObstacle)]
    assert casing, "a casing as a body of revolution"
    profile = np.array(casing[0].profile)
    assert 800 <= 2 * profile[:, 1].max() <= 1000
    assert 1300 <= np.ptp(profile[:, 0]) <= 1500
    slopes = np.diff(profile[:, 1]) / np.diff(profile[:, 0])
    assert (np.abs(slopes) > 0.05).sum() >= 3, "conical sections"
    assert (
        sum(isinstance(ob, TorusObstacle) and "flange" in ob.name for ob in engine.obstacles) >= 3
    )
    accessories = {
        ob.name.split("-")[0]
        for ob in engine.obstacles
        if not isinstance(ob, RevolveObstacle | TorusObstacle | MeshObstacle)
        and not ob.name.startswith("boss")
    }
    assert len([ob for ob in engine.obstacles if ob.name not in ("casing",)]) >= 12
    assert len(accessories) >= 10
    lo, hi = engine.bounds
    assert np.allclose(hi - lo, [1600, 1200, 1200])


def test_engine_field_fits_memory_budget(engine_field):
    assert engine_field.spacing.max() <= 5.0
    assert engine_field.memory_mb < 100


def test_eight_tasks_with_free_ports_blocked_lines_and_paper_distances(engine, engine_field):
    assert sorted(engine.tasks) == sorted(TASKS)
    for task in engine.tasks.values():
        assert 400 <= task.port_distance <= 900, task.name
        for port in (task.start, task.target):
            run = port.position + np.linspace(0, FREE_RUN_MM, 31)[:, None] * port.direction
            assert (engine.exact_distance(run) >= task.radius).all(), (task.name, port.name)
            assert not engine_field.collides(run, task.radius).any(), (task.name, port.name)
        line = task.start.position + np.linspace(0, 1, 1000)[:, None] * (
            task.target.position - task.start.position
        )
        assert engine_field.collides(line, task.radius).any(), f"{task.name} is trivial"


@pytest.mark.parametrize("name", TASKS)
def test_stored_route_is_feasible(engine, engine_field, name):
    routes = json.loads(ROUTES.read_text())
    task = engine.tasks[name]
    assert route_problems(engine, engine_field, task, routes[name]) == []
    s = np.asarray(routes[name]["s"])
    assert 1.0 * task.port_distance < s[-1] < 2.0 * task.port_distance


def test_route_check_catches_a_bad_route(engine, engine_field):
    routes = json.loads(ROUTES.read_text())
    task = engine.tasks["Pipe-1"]
    bad = dict(routes["Pipe-1"], kappa=[0.0] * len(routes["Pipe-1"]["kappa"]))  # straight
    problems = route_problems(engine, engine_field, task, bad)
    assert any("misses" in p for p in problems)
    assert any("collide" in p for p in problems)
