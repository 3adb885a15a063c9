"""Layout routing: two pipes whose independent routes overlap are delivered clear of each
other; rip-up when the first pipe boxes the second in; outputs; the scene's rules."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

from fpro.errors import InputError
from fpro.layout import (
    LayoutConfig,
    is_delivered,
    pairwise_gaps,
    pipe_clearances,
    route_layout,
    surface_gap,
    write_layout,
)
from fpro.route import route_pipe
from fpro.scene import load_field, scene_from_dict

pytestmark = pytest.mark.slow


def _independent_gap(scene, field) -> float:
    routed = {n: route_pipe(scene, n, None, field, method="search") for n in scene.tasks}
    assert all(is_delivered(r) for r in routed.values())
    return surface_gap(routed["P-1"].path, routed["P-2"].path)


@pytest.fixture(scope="module")
def crossing_layout(crossing):
    scene, field = crossing
    return route_layout(scene, list(scene.tasks), field, method="search")


def test_crossing_pipes_are_delivered_clear_of_each_other(crossing, crossing_layout, tmp_path):
    scene, field = crossing
    assert _independent_gap(scene, field) < scene.spec.pipe_clearance  # they overlap
    result = crossing_layout
    assert result.order == ["P-1", "P-2"]  # longest port distance first (560 vs 460 mm)
    assert sorted(result.delivered) == ["P-1", "P-2"] and not result.failures
    gap = surface_gap(result.routed["P-1"].path, result.routed["P-2"].path)
    assert gap >= scene.spec.pipe_clearance  # on the exact tube geometry, not the field
    files = write_layout(tmp_path, result)
    doc = json.loads(files["json"].read_text())
    assert doc["order"] == ["P-1", "P-2"] and doc["all_gaps_held"]
    assert doc["pairs"][0]["gap_mm"] == pytest.approx(gap, abs=1e-9)
    assert doc["min_gap_mm"] >= 5.0 and doc["rerouted"] == []
    mesh = trimesh.load(files["stl"], force="mesh")
    lo, hi = mesh.bounds
    assert lo[0] < 25 and hi[0] > 575 and lo[1] < 25 and hi[1] > 475  # both tubes


def test_a_pipe_clear_of_the_others_keeps_the_route_it_has_alone(two_pipe_scene):
    # P-2 parallels P-1 100 mm above it: their routes alone do not meet
    scene = scene_from_dict(two_pipe_scene([20, 250, 250], [580, 250, 250], [1, 0, 0],
                                           [-1, 0, 0]))  # fmt: skip
    field = load_field(scene, use_cache=False)
    alone = {n: route_pipe(scene, n, None, field, method="search") for n in scene.tasks}
    messages: list[str] = []
    result = route_layout(scene, list(scene.tasks), field, method="search",
                          log=messages.append)  # fmt: skip
    assert sorted(result.delivered) == ["P-1", "P-2"]
    second = result.order[1]
    assert f"{second}: its route alone clears the delivered pipes" in messages
    for name in scene.tasks:  # the same pipes, node for node
        mine, own = result.routed[name].path, alone[name].path
        for key in ("nodes_s", "nodes_kappa", "nodes_tau"):
            np.testing.assert_array_equal(getattr(mine, key), getattr(own, key))
    # without the shortcut the second pipe is routed against the first one's tube
    messages.clear()
    full = route_layout(scene, list(scene.tasks), field, method="search", log=messages.append,
                        config=LayoutConfig(alone_first=False))  # fmt: skip
    assert sorted(full.delivered) == ["P-1", "P-2"]
    assert not any("alone" in m for m in messages)


def test_rip_up_delivers_a_pipe_the_first_one_boxed_in(boxed_in):
    scene, field = boxed_in
    result = route_layout(scene, list(scene.tasks), field, method="search")
    assert sorted(result.delivered) == ["P-1", "P-2"] and not result.failures
    assert result.rerouted == ["P-1"]
    assert result.ripups[0]["failed"] == "P-2" and result.ripups[0]["ripped"] == ["P-1"]
    assert result.delivered == ["P-2", "P-1"]  # the failed pipe first, then the ripped one
    (gap,) = pairwise_gaps(result.paths()).values()
    assert gap >= scene.spec.pipe_clearance
    assert result.routed["P-2"].path.length == pytest.approx(140.0, abs=0.5)  # straight


def test_without_budget_the_failure_names_its_blocker(boxed_in):
    scene, field = boxed_in
    result = route_layout(scene, list(scene.tasks), field, method="search",
                          config=LayoutConfig(ripup_budget=0))  # fmt: skip
    assert result.delivered == ["P-1"] and result.rerouted == []
    assert result.failures["P-2"]["blocked_by"] == ["P-1"]
    assert result.failures["P-2"]["clearance_beyond_gap_mm"]["P-1"] < 0


def test_a_port_serving_two_pipes_is_refused(two_pipe_scene):
    doc = two_pipe_scene([300, 20, 165], [300, 480, 165], [0, 1, 0], [0, -1, 0])
    doc["pipes"][1]["target"] = "A"
    with pytest.raises(InputError, match=r"pipes\[1\]\.target = 'A': port 'A' serves two "
                                         r"pipes, 'P-1' and 'P-2'"):  # fmt: skip
        scene_from_dict(doc, file="engine.yaml")


def test_pipe_clearance_is_global_with_a_per_pipe_override(two_pipe_scene):
    doc = two_pipe_scene([300, 20, 165], [300, 480, 165], [0, 1, 0], [0, -1, 0],
                         pipe_clearance=8.0)  # fmt: skip
    doc["pipes"][1]["pipe_clearance"] = 12.0
    assert pipe_clearances(scene_from_dict(doc)) == {"P-1": 8.0, "P-2": 12.0}
    assert pipe_clearances(scene_from_dict(two_pipe_scene(
        [300, 20, 165], [300, 480, 165], [0, 1, 0], [0, -1, 0]))) == {"P-1": 5.0, "P-2": 5.0}
    doc["pipe_clearance"] = -1
    with pytest.raises(InputError, match="pipe_clearance"):
        scene_from_dict(doc)


def test_layout_pipes_keep_the_larger_pipe_clearance_of_a_pair(crossing, two_pipe_scene):
    _, field = crossing
    doc = two_pipe_scene([300, 20, 165], [300, 480, 165], [0, 1, 0], [0, -1, 0])
    doc["pipes"][1]["pipe_clearance"] = 15.0
    wide = scene_from_dict(doc)
    result = route_layout(wide, list(wide.tasks), field, method="search")
    assert sorted(result.delivered) == ["P-1", "P-2"]
    gap = surface_gap(result.routed["P-1"].path, result.routed["P-2"].path)
    assert gap >= 15.0 and np.isfinite(gap)


def test_a_pipe_not_delivered_alone_rips_up_nothing(crossing, monkeypatch):
    import dataclasses

    import fpro.layout.router as router

    scene, field = crossing
    calls: list[str] = []

    def route(scene_, name, policy_file, field_, **options):
        calls.append(name)
        routed = route_pipe(scene_, name, policy_file, field_, **options)
        if name != "P-2":
            return routed
        failed = dataclasses.replace(routed.closure, closed=False,
                                     message="not closed: end misses the port by 9 mm")
        return dataclasses.replace(routed, closure=failed)

    monkeypatch.setattr(router, "route_pipe", route)
    result = route_layout(scene, list(scene.tasks), field, method="search")
    assert result.delivered == ["P-1"] and result.ripups == [] and result.rerouted == []
    assert result.failures["P-2"]["blocked_by"] == []
    assert result.failures["P-2"]["message"] == "not closed: end misses the port by 9 mm"
    assert calls.count("P-2") == 1  # alone only: the tubes would only add obstacles
