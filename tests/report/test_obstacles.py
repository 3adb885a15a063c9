"""Display meshes agree with the scene's own signed distances, sizes and port directions."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from fpro.report.obstacles import PORT_CONE_LENGTH, decimate, obstacle_meshes, port_cones
from fpro.scene import scene_from_dict

R, L = 20.0, 60.0
SHAPES = [  # (obstacle, analytic volume), far apart so no two touch
    ({"type": "box", "name": "box", "position": [100, 100, 100], "size": [40, 30, 20],
      "rotation_deg": [30, 10, 60]}, 40 * 30 * 20),
    ({"type": "sphere", "position": [300, 100, 100], "radius": R}, 4 / 3 * math.pi * R**3),
    ({"type": "cylinder", "name": "cyl", "position": [500, 100, 100], "axis": [1, 1, 0],
      "radius": R, "length": L}, math.pi * R**2 * L),
    ({"type": "cone", "name": "cone", "position": [100, 300, 100], "axis": [0, 1, 1],
      "radius_start": 25, "radius_end": 5, "length": L},
     math.pi * L / 3 * (25**2 + 25 * 5 + 5**2)),
    ({"type": "torus", "name": "torus", "position": [300, 300, 100], "axis": [0, 0, 1],
      "major_radius": 40, "minor_radius": 8}, 2 * math.pi**2 * 40 * 8**2),
    ({"type": "capsule", "name": "capsule", "position": [500, 300, 100], "axis": [1, 0, 1],
      "radius": R, "length": L}, math.pi * R**2 * L + 4 / 3 * math.pi * R**3),
    ({"type": "revolve", "name": "casing", "position": [300, 500, 60], "axis": [0, 0, 1],
      "profile": [[0, 30], [40, 30], [80, 10]]},
     math.pi * 30**2 * 40 + math.pi * 40 / 3 * (30**2 + 30 * 10 + 10**2)),
]


@pytest.fixture(scope="module")
def shapes_scene(tmp_path_factory):
    folder = tmp_path_factory.mktemp("scene")
    trimesh.creation.icosphere(subdivisions=3, radius=1.0).export(folder / "ball.stl")
    obstacles = [ob for ob, _ in SHAPES]
    obstacles.append({"type": "mesh", "name": "cad", "file": "ball.stl", "scale": 25,
                      "position": [500, 500, 100]})
    doc = {
        "bounds": {"min": [0, 0, 0], "max": [600, 600, 200]},
        "obstacles": obstacles,
        "ports": [{"name": "P", "position": [300, 200, 100], "direction": [0, -1, 1],
                   "diameter": 10}],
    }
    return scene_from_dict(doc, base_dir=folder)


def test_vertices_lie_on_the_obstacle_surfaces(shapes_scene):
    meshes = obstacle_meshes(shapes_scene)
    assert [name for name, _ in meshes] == [
        "box", "obstacles[1]", "cyl", "cone", "torus", "capsule", "casing", "cad"]
    for name, mesh in meshes:
        d = shapes_scene.exact_distance(np.asarray(mesh.vertices), walls=False)
        assert np.abs(d).max() < 1e-6, name  # placed and sized as the collision model


@pytest.mark.parametrize(("index", "volume"), [(i, v) for i, (_, v) in enumerate(SHAPES)])
def test_volumes_match_the_shapes(shapes_scene, index, volume):
    name, mesh = obstacle_meshes(shapes_scene)[index]
    assert mesh.is_watertight, name
    assert mesh.volume == pytest.approx(volume, rel=0.06), name  # coarse tessellation


def test_port_cones_point_out_of_the_part(shapes_scene):
    ((name, cone),) = port_cones(shapes_scene)
    port = shapes_scene.ports["P"]
    along = (np.asarray(cone.vertices) - port.position) @ port.direction
    assert name == "P"
    assert along.min() == pytest.approx(0.0, abs=1e-9)
    assert along.max() == pytest.approx(PORT_CONE_LENGTH * port.diameter)
    tip = cone.vertices[np.argmax(along)]
    np.testing.assert_allclose(tip, port.position + along.max() * port.direction, atol=1e-9)


def test_decimate_keeps_the_shape_within_the_budget():
    sphere = trimesh.creation.icosphere(subdivisions=5, radius=100.0)  # 20480 faces
    thin = decimate(sphere, 2000)
    assert 200 < len(thin.faces) <= 2000
    radius = np.linalg.norm(thin.vertices, axis=1)
    assert radius.max() <= 100.0 + 1e-9 and radius.min() > 90.0  # merged towards the surface
    np.testing.assert_allclose(thin.bounds, sphere.bounds, atol=10.0)
    assert decimate(sphere, 30_000) is sphere  # within budget: untouched
