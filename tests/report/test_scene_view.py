"""The scene view: named obstacle groups in their own colours, every port labelled with no two
labels on top of each other, the pipes' colours, the whole box at true scale."""

from __future__ import annotations

import numpy as np
import pytest

from fpro.report.palette import pipe_colours
from fpro.report.scene_view import (
    LABEL_CHAR_PX,
    LABEL_HEIGHT_PX,
    label_shifts,
    obstacle_group,
    scene_figure,
    write_scene_html,
)
from fpro.scene import load_scene, scene_from_dict


@pytest.fixture(scope="module")
def grouped():
    doc = {
        "bounds": {"min": [0, 0, 0], "max": [800, 400, 200]},
        "obstacles": [
            {"type": "box", "name": "gearbox", "position": [100, 100, 50], "size": [40, 30, 20]},
            {"type": "box", "name": "gearbox-strut", "position": [200, 100, 50],
             "size": [10, 10, 10]},
            {"type": "sphere", "name": "valve_1", "position": [400, 100, 100], "radius": 20},
            {"type": "sphere", "position": [600, 300, 100], "radius": 20},
            {"type": "box", "name": "engine/casing", "position": [600, 100, 50],
             "size": [10, 10, 10]},
        ],
        "ports": [{"name": "A", "position": [50, 300, 100], "direction": [0, 1, 0],
                   "diameter": 10},
                  {"name": "B", "position": [750, 300, 100], "direction": [1, 0, 0],
                   "diameter": 10}],
        "pipes": [{"name": "T-1", "start": "A", "target": "B"}],
    }
    return scene_from_dict(doc)


def test_groups_are_named_by_the_first_word(grouped):
    assert [obstacle_group(grouped, i) for i in range(5)] == [
        "gearbox", "gearbox", "valve", "sphere", "engine"]
    fig = scene_figure(grouped)
    shown = [t for t in fig.data if t.type == "mesh3d" and t.showlegend and t.name != "ports"]
    assert [t.name for t in shown] == ["gearbox (2)", "valve (1)", "sphere (1)", "engine (1)"]
    colours = {t.legendgroup: t.color for t in fig.data if t.type == "mesh3d"}
    assert len({colours[g] for g in ("gearbox", "valve", "sphere", "engine")}) == 4
    assert [t.hovertext for t in fig.data if t.legendgroup == "gearbox"] == [
        "gearbox (gearbox)", "gearbox-strut (gearbox)"]


def test_ports_tasks_and_bounds(grouped):
    fig = scene_figure(grouped)
    layout = fig.layout.scene
    assert [a.text for a in layout.annotations] == ["A", "B"]
    assert layout.annotations[0].y == pytest.approx(300 + 60)  # at the arrow tip
    (task,) = [t for t in fig.data if t.name and t.name.startswith("T-1")]
    assert task.line.color == pipe_colours(["T-1"], ["T-1"])["T-1"]
    (box,) = [t for t in fig.data if t.name == "bounds"]
    points = np.column_stack([box.x, box.y, box.z]).astype(float)
    assert np.isnan(points[:, 0]).sum() == 12  # twelve edges
    corners = points[~np.isnan(points[:, 0])]
    np.testing.assert_array_equal(corners.min(axis=0), [0, 0, 0])
    np.testing.assert_array_equal(corners.max(axis=0), [800, 400, 200])
    assert layout.aspectmode == "manual"
    assert (layout.aspectratio.x, layout.aspectratio.y, layout.aspectratio.z) == (1, 0.5, 0.25)
    assert list(layout.zaxis.range) == [0, 200]


def test_label_shifts_keep_labels_apart():
    names = ["pump-outlet", "hx-fuel-in", "p3-tap", "far-away"]
    screen = np.array([[0.0, 0.0], [10.0, 4.0], [5.0, -3.0], [500.0, 0.0]])
    shifts = label_shifts(names, screen)
    assert shifts[0] == 0.0 and shifts[3] == 0.0  # nothing in the way
    boxes = [(x - LABEL_CHAR_PX * len(n) / 2, x + LABEL_CHAR_PX * len(n) / 2,
              y + dy - LABEL_HEIGHT_PX / 2, y + dy + LABEL_HEIGHT_PX / 2)
             for n, (x, y), dy in zip(names, screen, shifts, strict=True)]
    for i in range(len(boxes)):
        for j in range(i):
            a, b = boxes[i], boxes[j]
            assert not (a[0] < b[1] and b[0] < a[1] and a[2] < b[3] and b[2] < a[3]), (i, j)


def test_aeroengine_view_file(tmp_path):
    scene = load_scene("aeroengine")
    out = tmp_path / "scene.html"
    write_scene_html(scene, out)
    page = out.read_text(encoding="utf-8")
    assert "flange (5)" in page and "boss (4)" in page and "pump-outlet" in page
    assert 'src="https://cdn' not in page
