"""``fpro scene export`` keeps every obstacle its own body (STL solids, OBJ objects, or a
folder of meshes with a scene file that loads them back as separate obstacles)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from fpro.errors import InputError
from fpro.scene import load_scene, scene_from_dict
from fpro.scene.export import export_scene

#: Two boxes that overlap (a merged mesh of them has no valid inside test) and a sphere.
OVERLAP = {
    "name": "overlap",
    "bounds": {"min": [-200, -200, -200], "max": [200, 200, 200]},
    "resolution": 10,
    "obstacles": [
        {"type": "box", "name": "a", "position": [0, 0, 0], "size": [100, 100, 100]},
        {"type": "box", "name": "b", "position": [40, 0, 0], "size": [100, 60, 60],
         "clearance": 5},
        {"type": "sphere", "name": "ball", "position": [-120, 0, 0], "radius": 30},
    ],
}


@pytest.fixture
def scene():
    return scene_from_dict(OVERLAP, file="overlap.yaml")


def test_stl_has_one_named_solid_per_obstacle(scene, tmp_path):
    export_scene(scene, tmp_path / "o.stl", None)
    text = (tmp_path / "o.stl").read_text()
    assert [ln.split()[1] for ln in text.splitlines() if ln.startswith("solid ")] == \
        ["a", "b", "ball"]
    loaded = trimesh.load(tmp_path / "o.stl")
    assert isinstance(loaded, trimesh.Scene) and sorted(loaded.geometry) == ["a", "b", "ball"]
    assert all(g.is_watertight for g in loaded.geometry.values())
    np.testing.assert_allclose(loaded.geometry["b"].bounds, [[-10, -30, -30], [90, 30, 30]],
                               atol=1e-9)  # fmt: skip


def test_obj_has_one_named_object_per_obstacle(scene, tmp_path):
    export_scene(scene, tmp_path / "o.obj", None)
    names = [ln[2:] for ln in (tmp_path / "o.obj").read_text().splitlines() if ln[:2] == "o "]
    assert names == ["a", "b", "ball"]


def test_a_folder_loads_back_as_separate_mesh_obstacles(scene, tmp_path):
    export_scene(scene, tmp_path / "out", None)
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == \
        ["a.stl", "b.stl", "ball.stl", "scene.yaml"]
    back = load_scene(tmp_path / "out" / "scene.yaml")
    assert [ob.type for ob in back.spec.obstacles] == ["mesh"] * 3
    assert [ob.clearance for ob in back.spec.obstacles] == [0.0, 5.0, 0.0]
    rng = np.random.default_rng(0)
    pts = np.vstack([rng.uniform(-100, 120, (300, 3)),
                     [[45.0, 0.0, 0.0], [60.0, 10.0, 10.0]]])  # inside the overlap
    ours, theirs = back.exact_distance(pts), scene.exact_distance(pts)
    near_boxes = np.abs(pts[:, 0] + 120).clip(0) > 60  # away from the tessellated sphere
    np.testing.assert_allclose(ours[near_boxes], theirs[near_boxes], atol=1e-6)
    assert ours[-2] < 0 and ours[-1] < 0  # the overlap is inside, not a hole


def test_a_ply_of_several_bodies_is_refused_before_writing(scene, tmp_path):
    with pytest.raises(InputError, match="PLY file holds one body and the scene has 3"):
        export_scene(scene, tmp_path / "o.ply", tmp_path / "ports.json")
    assert not list(tmp_path.iterdir())


def test_the_builtin_engine_exports_every_obstacle_apart(tmp_path):
    engine = load_scene("aeroengine")
    export_scene(engine, tmp_path / "engine.stl", None)
    solids = [ln for ln in (tmp_path / "engine.stl").read_text().splitlines()
              if ln.startswith("solid ")]  # fmt: skip
    assert len(solids) == len(engine.spec.obstacles) == len(set(solids))
