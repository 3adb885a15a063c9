"""``extends``: a scene built on another one (docs/scene-format.md)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
import yaml

from fpro.errors import InputError
from fpro.scene import load_scene


def _write(path, doc):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(doc))
    return path


BASE = {
    "name": "base",
    "description": "a block and a ball",
    "bounds": {"min": [-150, -150, -150], "max": [150, 150, 150]},
    "resolution": 5,
    "obstacles": [{"type": "mesh", "name": "ball", "file": "parts/ball.stl"}],
    "ports": [
        {"name": "A", "position": [-100, 0, 0], "direction": [1, 0, 0]},
        {"name": "B", "position": [100, 0, 0], "direction": [-1, 0, 0]},
    ],
    "pipes": [{"name": "P-1", "start": "A", "target": "B"}],
    "manufacturing": {"R_min_mm": 90, "k": 1.2},
}


@pytest.fixture
def base_file(tmp_path):
    (tmp_path / "engine" / "parts").mkdir(parents=True)
    trimesh.creation.icosphere(radius=30).export(tmp_path / "engine" / "parts" / "ball.stl")
    return _write(tmp_path / "engine" / "base.yaml", BASE)


def test_a_variant_appends_tasks_and_merges_settings(tmp_path, base_file):
    variant = _write(tmp_path / "variants" / "more.yaml", {
        "extends": "../engine/base.yaml",
        "name": "more",
        "ports": [{"name": "C", "position": [0, -100, 0], "direction": [0, 1, 0]},
                  {"name": "D", "position": [0, 100, 50], "direction": [0, -1, 0]}],
        "pipes": [{"name": "P-2", "start": "C", "target": "D"}],
        "manufacturing": {"k": 1.5},
    })  # fmt: skip
    scene = load_scene(variant)
    base = load_scene(base_file)
    assert scene.name == "more" and scene.spec.description == ""  # never inherited
    assert list(scene.tasks) == ["P-1", "P-2"] and list(scene.ports) == ["A", "B", "C", "D"]
    assert scene.manufacturing.k == 1.5 and scene.manufacturing.R_min_mm == 90
    # the base's mesh is read relative to the base's folder, not the variant's
    assert len(scene.meshes) == 1 and scene.meshes[0].digest == base.meshes[0].digest
    p = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 60.0]])
    np.testing.assert_allclose(scene.exact_distance(p), base.exact_distance(p))
    assert scene.digest != base.digest


def test_the_dense_built_in_engine_is_the_engine_plus_eight_pipes():
    engine, dense = load_scene("aeroengine"), load_scene("aeroengine-dense")
    assert len(dense.tasks) == 16 and list(dense.tasks)[:8] == list(engine.tasks)
    for name in engine.tasks:
        assert dense.task_fingerprint(name) == engine.task_fingerprint(name)
    ends = [p for t in dense.tasks.values() for p in (t.start.name, t.target.name)]
    assert len(ends) == len(set(ends)) == len(dense.ports)  # every port used once
    assert len(dense.spec.obstacles) == len(engine.spec.obstacles) + 16  # a boss per port


@pytest.mark.parametrize(
    ("extends", "message"),
    [("no-such-engine", "no such built-in scene"), ("missing.yaml", "scene file not found"),
     (3, "must name a built-in scene")],
)  # fmt: skip
def test_a_bad_base_names_the_field(tmp_path, extends, message):
    file = _write(tmp_path / "v.yaml", {"extends": extends, "name": "v"})
    with pytest.raises(InputError, match=message):
        load_scene(file)


def test_scenes_that_extend_each_other_are_refused(tmp_path):
    _write(tmp_path / "a.yaml", {"extends": "b.yaml", "name": "a"})
    _write(tmp_path / "b.yaml", {"extends": "./a.yaml", "name": "b"})
    with pytest.raises(InputError, match="in a loop") as err:
        load_scene(tmp_path / "a.yaml")
    assert "a.yaml -> " in str(err.value) and "b.yaml" in str(err.value)


def test_a_variant_reusing_a_base_name_is_refused(tmp_path, base_file):
    file = _write(tmp_path / "engine" / "dup.yaml", {
        "extends": "base.yaml", "name": "dup",
        "ports": [{"name": "A", "position": [0, -100, 0], "direction": [0, 1, 0]}],
    })  # fmt: skip
    with pytest.raises(InputError, match="duplicate name"):
        load_scene(file)
